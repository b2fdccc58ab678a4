"""`bench sim`, `bench dsp`, `bench teacher` and `bench radhar` run on small inputs and write their figures
(benchmarks, not timed tests: only the counts are checked)."""

from __future__ import annotations

import importlib
import json

from radteach.bench import PARTS


def run_part(part: str, args: list[str], out) -> dict:
    assert importlib.import_module(PARTS[part][0]).main(["--json", str(out), *args]) == 0
    return json.loads(out.read_text())


def test_bench_sim_and_dsp_time_what_they_name(tmp_path):
    sim = run_part("sim", ["--frames", "2"], tmp_path / "sim.json")
    for part in ("radar", "camera_400lx", "camera_2lx"):
        assert sim[part]["people"] == 3 and sim[part]["frames_per_s"] > 0
    dsp = run_part("dsp", ["--calls", "1", "--targets", "1"], tmp_path / "dsp.json")
    chain = ("range_fft", "clutter_removal", "doppler_fft", "noncoherent_sum", "cfar", "angle", "dbscan", "tracker")
    assert all(dsp["stage_s"][stage] > 0 for stage in chain) and "memory" not in dsp
    assert dsp["detections_per_frame"]["mean"] > 0


def test_bench_teacher_runs_the_frames_asked_for(tmp_path):
    overrides = ["--", f"cache_dir={tmp_path / 'cache'}", "sim.duration_s=1"]
    figures = run_part("teacher", ["--frames", "6", "--threads", "1", *overrides], tmp_path / "teacher.json")
    assert figures["frames"] == 6 and figures["threads"] == 1 and figures["size"] == [320, 240]
    assert 0 < figures["detector_s"] + figures["pose_s"] + figures["activity_s"] <= figures["seconds"]


def radhar_text(frames: int, points_per_frame: int) -> str:
    """RadHAR's rostopic-echo blocks (see tests/io/test_radhar.py), a new frame at each point_id 0."""
    blocks = []
    for f in range(frames):
        for p in range(points_per_frame):
            blocks.append(
                f"header: \n  seq: {f * points_per_frame + p}\n  stamp: \n    secs: {1000 + f // 30}\n"
                f"    nsecs: {(f % 30) * 33_000_000}\n  frame_id: \"ti_mmwave\"\npoint_id: {p}\nx: 1.5\ny: 0.25\n"
                f"z: -0.5\nrange: 1.6\nvelocity: 0.0\ndoppler_bin: 8\nbearing: 9.4\nintensity: 30.5\n---\n"
            )
    return "".join(blocks)


def test_bench_radhar_counts_a_root_and_removes_its_cache(tmp_path):
    root = tmp_path / "Train"
    for activity in ("walk", "boxing"):
        (root / activity).mkdir(parents=True)
        (root / activity / "a.txt").write_text(radhar_text(71, 3))
    cache = tmp_path / "cache"
    figures = run_part("radhar", ["--train-root", str(root), "--cache-dir", str(cache)], tmp_path / "radhar.json")
    assert (figures["files"], figures["frames"], figures["points"]) == (2, 142, 426)
    assert figures["windows_60_10"] == 4  # per file: 60 frames from 0 and 10 (the last frame unused)
    assert figures["cache_megabytes"] > 0 and list(cache.iterdir()) == []
