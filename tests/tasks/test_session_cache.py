"""Cached per-session results: written under a private name, published whole, and removed if the work fails."""

from __future__ import annotations

import pytest

from radteach.tasks.session_cache import writing


def test_a_finished_result_is_published_and_a_failed_one_leaves_nothing(tmp_path):
    out = tmp_path / "session_a"
    with writing(out) as partial:
        assert partial.parent == tmp_path and partial.name.startswith(".partial-session_a-")
        (partial / "eval.json").write_text("{}")
        assert not out.exists()  # nobody sees the result before it is whole
    assert (out / "eval.json").is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["session_a"]
    failed = tmp_path / "session_b"
    with pytest.raises(OSError, match="No space left"), writing(failed) as partial:
        (partial / "track_frames.npz").write_bytes(b"half")
        raise OSError(28, "No space left on device")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["session_a"]


def test_a_result_another_process_published_first_is_kept(tmp_path):
    out = tmp_path / "session_a"
    out.mkdir()
    (out / "eval.json").write_text("first")
    with writing(out) as partial:
        (partial / "eval.json").write_text("second")
    assert (out / "eval.json").read_text() == "first" and sorted(p.name for p in tmp_path.iterdir()) == ["session_a"]
