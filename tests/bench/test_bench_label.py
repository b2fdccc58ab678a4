"""`bench label` runs on a short simulated session and writes its figures (a benchmark, not a timed test)."""

from __future__ import annotations

import json

import pytest

from radteach.bench.label import main


def test_bench_label_counts_the_session_and_its_labeled_samples(tmp_path):
    out = tmp_path / "bench.json"
    args = ["--duration", "5", "--repeats", "1", "--threads", "1", "--json", str(out)]
    assert main([*args, "--", f"cache_dir={tmp_path / 'cache'}", "label.assign=paper"]) == 0
    figures = json.loads(out.read_text())
    assert figures["radar_frames"] == 100 and 74 <= figures["camera_frames"] <= 75  # 5 s at 20 Hz and 15 fps
    assert 0 < figures["labeled_samples"] <= figures["radar_track_frames"]
    assert figures["labeler_samples_per_s"] == pytest.approx(figures["labeled_samples"] / figures["labeler_s"])
    assert figures["chain_samples_per_s"] < figures["labeler_samples_per_s"]
    assert figures["assign"] == "paper" and figures["torch_threads"] == 1


def test_bench_refuses_an_existing_json_before_any_work(tmp_path, capsys):
    out = tmp_path / "mine.json"
    out.write_text("{}")
    with pytest.raises(SystemExit) as exit_info:
        main(["--json", str(out), "--", f"cache_dir={tmp_path / 'cache'}"])
    assert exit_info.value.code == 2 and "mine.json exists" in capsys.readouterr().err
    assert out.read_text() == "{}" and not (tmp_path / "cache").exists()
