"""Per-session results computed once, in parallel, and cached as folders (`prepare_sessions`, `prepare_points`).

Each result is a folder written under a private temporary name and renamed when complete, so an
interrupted run leaves no half-written result; a folder counts as done when its ``marker`` file exists.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from radteach.cache_key import partial_path


def new_partial(out: Path) -> Path:
    """An empty private folder beside ``out`` to write the result into (see `publish`)."""
    partial = partial_path(out)
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    return partial


def publish(partial: Path, out: Path) -> None:
    """Rename the finished ``partial`` to ``out`` (dropped if another process published it meanwhile)."""
    try:
        partial.rename(out)
    except OSError:
        shutil.rmtree(partial, ignore_errors=True)


def compute_missing(
    work: Callable[[str, Any, str], str],
    sessions: Sequence[Path],
    cfg: Any,
    outs: Sequence[Path],
    marker: str,
    workers: int = 1,
    on_done: Callable[[Path], None] | None = None,
) -> None:
    """Call ``work(session, cfg, out)`` for every out folder without ``marker``, in ``workers`` processes;
    ``on_done(out)`` is called for every folder, cached or computed."""
    todo = [(str(s), str(o)) for s, o in zip(sessions, outs, strict=True) if not (o / marker).is_file()]
    for o in outs:
        if (o / marker).is_file() and on_done:
            on_done(o)
    if workers <= 1 or len(todo) <= 1:
        for s, o in todo:
            work(s, cfg, o)
            if on_done:
                on_done(Path(o))
        return
    with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
        for f in [pool.submit(work, s, cfg, o) for s, o in todo]:
            done = Path(f.result())
            if on_done:
                on_done(done)
