"""The AP50 comparison of a camera-only and a fusion student (Faster R-CNN vs rcf) beside the RCF paper's figures."""

from __future__ import annotations

from radteach.eval.detection_table import ap50_table, markdown


def _metrics() -> dict[str, float]:
    m = {}
    for s, base in (("yolox", 0.3), ("rv_yolox", 0.6), ("faster_rcnn", 0.25), ("rcf", 0.5)):
        for g in ("", "indoor_lowlight/", "outdoor_far/"):
            for k in ("AP", "AP50", "APs", "AR100"):
                m[f"{s}/test/{g}{k}"] = base
    m["rcf/test/outdoor_far/AP50"] = -1.0  # COCO's "no ground truth"
    return m


def test_ap50_rows_per_group_differences_and_the_paper_row():
    rows = ap50_table(_metrics(), "faster_rcnn", "rcf").splitlines()
    assert rows[0] == "| test sessions | faster_rcnn AP50 | rcf AP50 | difference |"
    assert rows[2] == "| all | 0.250 | 0.500 | +0.250 |"
    assert rows[3] == "| indoor_lowlight | 0.250 | 0.500 | +0.250 |"
    assert rows[4] == "| outdoor_far | 0.250 | n/a | n/a |"
    assert rows[5].startswith("| RCF paper") and rows[5].endswith("| 0.642 | 0.925 | +0.283 |")


def test_markdown_pairs_camera_and_fusion_students():
    text = markdown(_metrics(), ["yolox", "rv_yolox", "faster_rcnn", "rcf"])
    assert "### AP50: yolox vs rv_yolox" in text and "### AP50: faster_rcnn vs rcf" in text
    assert "### targets (issue 8): faster_rcnn vs rcf" in text
    assert "| faster_rcnn | 0.250 | 0.250 |" in text  # every student in the RV-YOLOX-table metrics
