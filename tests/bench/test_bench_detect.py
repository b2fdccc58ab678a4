"""`bench detect` runs and writes its figures (a benchmark, not a timed test)."""

from __future__ import annotations

import json

from radteach.bench import PARTS
from radteach.bench.detect import DETECTORS, main


def test_bench_detect_writes_frames_per_second_of_every_detector(tmp_path):
    assert "detect" in PARTS
    out = tmp_path / "bench.json"
    args = ["--threads", "1", "--frames", "1", "--warmup", "0", "--width", "96", "--height", "64", "--json", str(out)]
    assert main(args) == 0
    figures = json.loads(out.read_text())
    assert figures["yolox/frames_per_s"] > 0 and figures["rv_yolox/frames_per_s"] > 0
    assert figures["rv_yolox/params"] > figures["yolox/params"] and figures["rv_yolox/radar_image_s"] > 0
    assert all(figures[f"{name}/frames_per_s"] > 0 for name in DETECTORS)
