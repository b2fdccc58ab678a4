"""Markdown tables of a fusion detection run's metrics.json (`tasks.fusion_det`): the RV-YOLOX-table
metrics per group and student, the AP50 comparison of a camera-only student and its fusion student per
group beside the paper's figures (RCF's table is AP50: Faster R-CNN vs rcf), issue 8's targets, and the two
papers' own figures. `+exp=fusion_det` writes them into its run folder as ``fusion_tables.md``.

``python -m radteach.eval.detection_table RUN_DIR/metrics.json [camera fusion [camera fusion ...]]`` prints
them (default ``yolox rv_yolox``; e.g. ``faster_rcnn rcf``, or all four of a run that trained them).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

METRICS = ("AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100")

TARGETS = (
    ("indoor_lowlight", "AP50", 0.20, "fusion AP50 >= camera-only AP50 + 0.20 in low light"),
    ("indoor_normal", "AP", -0.01, "fusion AP >= camera-only AP - 0.01 in normal light (indoor)"),
    ("outdoor_near", "AP", -0.01, "fusion AP >= camera-only AP - 0.01 in normal light (outdoor, near)"),
    ("outdoor_far", "AP", -0.01, "fusion AP >= camera-only AP - 0.01 in normal light (outdoor, far)"),
    ("outdoor_far", "APs", 0.05, "fusion AP_small >= camera-only AP_small + 0.05 far away"),
)
"""(group, metric, smallest fusion − camera difference, wording) of issue 8."""

PAPER_AP50 = {
    "rv_yolox": ("RV-YOLOX paper: AP50, YOLOX-X → RV-YOLOX-X (waterways)", 0.872, 0.912),
    "rcf": ("RCF paper: person AP50, Faster R-CNN VGG-16 → RCF (their data)", 0.6422, 0.9252),
}
"""Per fusion student: (wording, camera-only AP50, fusion AP50) reported by its paper (other data and sizes)."""


PAPERS = (
    ("RV-YOLOX (waterways, YOLOX-X → RV-YOLOX-X)", "AP", 0.649, 0.734),
    ("RV-YOLOX (waterways, YOLOX-X → RV-YOLOX-X)", "AP50", 0.872, 0.912),
    ("RV-YOLOX (waterways, YOLOX-X → RV-YOLOX-X)", "AR100", 0.744, 0.793),
    ("RCF (their data, Faster R-CNN VGG-16 → RCF)", "person AP50", 0.6422, 0.9252),
    ("RCF (their data, Faster R-CNN VGG-16 → RCF)", "mAP (AP50)", 0.5695, 0.8786),
)
"""(paper, metric, camera-only, fusion) as the two detection papers report them: for orientation only."""


def papers_table() -> str:
    """The two detection papers' own figures (`PAPERS`; other data, sizes and training budgets)."""
    lines = ["| paper | metric | camera-only | fusion | difference |", "|---|---|---|---|---|"]
    lines += [f"| {paper} | {m} | {c:.3f} | {f:.3f} | {f - c:+.3f} |" for paper, m, c, f in PAPERS]
    return "\n".join(lines)


def groups_of(metrics: Mapping[str, float], student: str) -> list[str]:
    """The result groups (environments) that ``student`` has test metrics for, sorted."""
    prefix = f"{student}/test/"
    return sorted({k[len(prefix) :].split("/")[0] for k in metrics if k.startswith(prefix) and k.count("/") == 3})


def _fmt(v: float | None) -> str:
    if v is None:
        return "—"
    return "n/a" if v < 0 else f"{v:.3f}"


def metric_table(metrics: Mapping[str, float], students: Sequence[str], group: str = "") -> str:
    """One markdown table: a row per student (and their difference) of `METRICS` in ``group`` ('' = all)."""
    g = f"{group}/" if group else ""
    lines = ["| student | " + " | ".join(METRICS) + " |", "|---" * (len(METRICS) + 1) + "|"]
    for s in students:
        lines.append(f"| {s} | " + " | ".join(_fmt(metrics.get(f"{s}/test/{g}{m}")) for m in METRICS) + " |")
    if len(students) == 2:
        a, b = students
        cells = []
        for m in METRICS:
            va, vb = metrics.get(f"{a}/test/{g}{m}"), metrics.get(f"{b}/test/{g}{m}")
            cells.append("n/a" if va is None or vb is None or va < 0 or vb < 0 else f"{vb - va:+.3f}")
        lines.append(f"| {b} − {a} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def target_table(metrics: Mapping[str, float], camera: str = "yolox", fusion: str = "rv_yolox") -> str:
    """Issue 8's `TARGETS`: camera-only and fusion values, the difference, the bound and met / missed."""
    lines = ["| target | camera | fusion | difference | needed | verdict |", "|---|---|---|---|---|---|"]
    for group, m, bound, text in TARGETS:
        c, f = metrics.get(f"{camera}/test/{group}/{m}"), metrics.get(f"{fusion}/test/{group}/{m}")
        if c is None or f is None or c < 0 or f < 0:
            lines.append(f"| {text} | {_fmt(c)} | {_fmt(f)} | n/a | {bound:+.2f} | not measurable |")
            continue
        d = f - c
        lines.append(f"| {text} | {c:.3f} | {f:.3f} | {d:+.3f} | {bound:+.2f} | {'met' if d >= bound else 'missed'} |")
    return "\n".join(lines)


def ap50_table(metrics: Mapping[str, float], camera: str = "faster_rcnn", fusion: str = "rcf") -> str:
    """AP50 of ``camera`` and ``fusion`` over all test sessions and per group, their difference, and the paper's
    figures (`PAPER_AP50`) where the fusion student has them."""
    lines = [f"| test sessions | {camera} AP50 | {fusion} AP50 | difference |", "|---|---|---|---|"]
    for g in ["", *groups_of(metrics, camera)]:
        key = f"test/{g}/AP50" if g else "test/AP50"
        c, f = metrics.get(f"{camera}/{key}"), metrics.get(f"{fusion}/{key}")
        d = "n/a" if c is None or f is None or c < 0 or f < 0 else f"{f - c:+.3f}"
        lines.append(f"| {g or 'all'} | {_fmt(c)} | {_fmt(f)} | {d} |")
    if fusion in PAPER_AP50:
        text, c, f = PAPER_AP50[fusion]
        lines.append(f"| {text} | {c:.3f} | {f:.3f} | {f - c:+.3f} |")
    return "\n".join(lines)


def markdown(metrics: Mapping[str, float], students: Sequence[str]) -> str:
    """All tables: overall and per group for every student; for each (camera, fusion) pair of ``students``
    (when their number is even: first and second, third and fourth, ...) the AP50 comparison and the targets."""
    parts = ["### all test sessions", metric_table(metrics, students)]
    for g in groups_of(metrics, students[0]):
        parts += [f"### {g}", metric_table(metrics, students, g)]
    if len(students) % 2 == 0:
        for camera, fusion in zip(students[0::2], students[1::2], strict=True):
            parts += [f"### AP50: {camera} vs {fusion}", ap50_table(metrics, camera, fusion)]
            parts += [f"### targets (issue 8): {camera} vs {fusion}", target_table(metrics, camera, fusion)]
    parts += ["### The papers' own figures (other data, sizes and training budgets)", papers_table()]
    return "\n\n".join(parts) + "\n"


if __name__ == "__main__":
    data = json.loads(Path(sys.argv[1]).read_text())
    print(markdown(data, sys.argv[2:] if len(sys.argv) >= 4 else ["yolox", "rv_yolox"]))
