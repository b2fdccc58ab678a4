"""The fusion run's markdown tables: values, differences, COCO's −1 as n/a, target verdicts."""

from __future__ import annotations

from radteach.eval.detection_table import groups_of, markdown, metric_table, target_table


def _metrics() -> dict[str, float]:
    m = {}
    for s, base in (("yolox", 0.3), ("rv_yolox", 0.6)):
        for g in ("", "indoor_lowlight/", "indoor_normal/", "outdoor_far/", "outdoor_near/"):
            for k in ("AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100"):
                m[f"{s}/test/{g}{k}"] = base
        m[f"{s}/test/APl"] = -1.0
        m[f"{s}/train/seconds"] = 10.0
    m["rv_yolox/test/indoor_normal/AP"] = 0.2  # worse than camera-only by 0.1
    return m


def test_tables_show_values_differences_and_undefined_metrics():
    m = _metrics()
    assert groups_of(m, "yolox") == ["indoor_lowlight", "indoor_normal", "outdoor_far", "outdoor_near"]
    table = metric_table(m, ["yolox", "rv_yolox"])
    rows = table.splitlines()
    assert rows[2].startswith("| yolox | 0.300 | 0.300") and "n/a" in rows[2]
    assert rows[4].startswith("| rv_yolox − yolox | +0.300")
    assert "### outdoor_far" in markdown(m, ["yolox", "rv_yolox"])


def test_target_verdicts():
    rows = target_table(_metrics()).splitlines()[2:]
    assert "low light" in rows[0] and rows[0].endswith("| +0.300 | +0.20 | met |")
    assert "normal light (indoor)" in rows[1] and rows[1].endswith("| -0.100 | -0.01 | missed |")
    assert rows[4].endswith("| +0.300 | +0.05 | met |")
