"""The sweep table: mean ± std per environment from the jobs' metrics.json, and the bar chart."""

from __future__ import annotations

import json

from radteach.eval.sweep_table import sweep_table


def test_table_averages_each_environment_over_its_jobs(tmp_path):
    jobs = [("indoor_normal", 0.90, 0.80), ("indoor_normal", 0.94, 0.84), ("outdoor_far", 0.70, 0.60),
            ("indoor_lowlight", 0.1, 0.7), ("indoor_lowlight", 0.1, 0.6)]  # fmt: skip
    for k, (env, camera, radar) in enumerate(jobs):
        d = tmp_path / str(k)
        d.mkdir()
        fit = "[indoor_normal, outdoor_far]" if k == 4 else "indoor_normal" if k == 3 else "null"
        (d / "config.yaml").write_text(f"env:\n  name: {env}\nsessions:\n  train_env: {fit}\n")
        metrics = {
            "test/camera_acc": camera,
            "test/radar_acc": radar,
            "test/radar_gt_acc": 0.5,
            "test/similarity": 1 - abs(camera - radar),
        }
        (d / "metrics.json").write_text(json.dumps(metrics))
    table = sweep_table(tmp_path)
    row = next(line for line in table.splitlines() if line.startswith("| indoor_normal"))
    cells = [c.strip() for c in row.split("|")]
    assert cells[2] == "2" and cells[3] == "92.0 ± 2.0" and cells[4] == "82.0 ± 2.0" and cells[6] == "90.0 ± 0.0"
    assert "| outdoor_far | 1 | 70.0 ± 0.0" in table
    assert "| indoor_lowlight | 1 | 10.0 ± 0.0 | 70.0 ± 0.0" in table  # one daylight room: the paper's row
    assert "| indoor_lowlight, trained on indoor_normal + outdoor_far | 1 | 10.0 ± 0.0 | 60.0 ± 0.0" in table
    assert (tmp_path / "paper_tables.md").is_file() and (tmp_path / "figure8.png").is_file()
