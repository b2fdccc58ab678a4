"""Per-session results computed once, in parallel, and cached as folders (`prepare_sessions`, `prepare_points`).

Each result is a folder written under a private temporary name and renamed when complete, so an
interrupted run leaves no half-written result; a folder counts as done when its ``marker`` file exists.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from radteach.cache_key import partial_path


@contextmanager
def writing(out: Path) -> Iterator[Path]:
    """An empty private folder beside ``out`` to write the result into. When the block ends it is renamed to
    ``out`` (or dropped if another process published ``out`` meanwhile); if the block fails it is removed."""
    partial = partial_path(out)
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    try:
        yield partial
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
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
