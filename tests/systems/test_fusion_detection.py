"""COCO metrics of the detection system against pycocotools' own COCOeval and a hand computation."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

from radteach.systems.fusion_detection import COCO_NAMES, CocoMetrics

# Three images: per image (ground truth boxes, ignore flags, detections (box, score)).
IMAGES = [
    (
        [[10, 10, 50, 90], [100, 20, 130, 80]],
        [False, False],
        [([12, 11, 50, 88], 0.9), ([101, 22, 131, 79], 0.6), ([200, 50, 220, 90], 0.7)],
    ),
    ([[40, 40, 60, 70]], [False], [([42, 40, 61, 72], 0.8), ([150, 10, 300, 200], 0.3)]),
    ([[5, 5, 25, 30], [60, 60, 200, 230]], [False, True], [([80, 70, 190, 220], 0.95), ([6, 5, 20, 28], 0.5)]),
]


def pycocotools_stats(images) -> np.ndarray:
    gt = {"images": [], "annotations": [], "categories": [{"id": 1, "name": "person"}]}
    dets = []
    for i, (boxes, ignore, found) in enumerate(images):
        gt["images"].append({"id": i + 1, "width": 320, "height": 240})
        for (x0, y0, x1, y1), crowd in zip(boxes, ignore, strict=True):
            w, h = x1 - x0, y1 - y0
            gt["annotations"].append(
                {
                    "id": len(gt["annotations"]) + 1,
                    "image_id": i + 1,
                    "category_id": 1,
                    "bbox": [x0, y0, w, h],
                    "area": w * h,
                    "iscrowd": int(crowd),
                }
            )
        for (x0, y0, x1, y1), score in found:
            dets.append({"image_id": i + 1, "category_id": 1, "bbox": [x0, y0, x1 - x0, y1 - y0], "score": score})
    coco = COCO()
    coco.dataset = gt
    coco.createIndex()
    ev = COCOeval(coco, coco.loadRes(dets), "bbox")
    ev.evaluate()
    ev.accumulate()
    ev.summarize()
    return ev.stats


def radteach_metrics(images, groups=None) -> dict[str, float]:
    metric = CocoMetrics()
    preds = [
        {
            "boxes": torch.tensor([b for b, _ in found], dtype=torch.float32).reshape(-1, 4),
            "scores": torch.tensor([s for _, s in found], dtype=torch.float32),
            "labels": torch.zeros(len(found), dtype=torch.long),
        }
        for _, _, found in images
    ]
    targets = [
        {
            "boxes": torch.tensor(boxes, dtype=torch.float32),
            "labels": torch.zeros(len(boxes), dtype=torch.long),
            "ignore": torch.tensor(ignore),
        }
        for boxes, ignore, _ in images
    ]
    metric.update(preds, targets, groups)
    return metric.compute()


def test_ap_equals_pycocotools_cocoeval_on_a_hand_made_example():
    stats = pycocotools_stats(IMAGES)
    got = radteach_metrics(IMAGES)
    assert list(got) == list(COCO_NAMES.values())
    np.testing.assert_allclose([got[k] for k in COCO_NAMES.values()], stats[:9], atol=1e-6)
    assert 0 < got["AP"] < got["AP50"] <= 1


def test_ap50_by_hand_and_per_group_figures():
    # One image, two people; the best-scored detection hits one, the next is a false positive, one is missed:
    # precision 1 up to recall 0.5, nothing beyond → COCO's 101-point AP50 = 51 / 101.
    one = [
        ([[10, 10, 50, 90], [100, 20, 130, 80]], [False, False], [([10, 10, 50, 90], 0.9), ([200, 0, 240, 60], 0.8)])
    ]
    got = radteach_metrics(one)
    assert got["AP50"] == pytest.approx(51 / 101)
    assert got["AR100"] == pytest.approx(0.5) and got["APl"] == -1  # no large person (area > 96²)
    groups = radteach_metrics(IMAGES + one, groups=["a", "a", "a", "b"])
    for k in COCO_NAMES.values():
        assert groups[f"a/{k}"] == pytest.approx(radteach_metrics(IMAGES)[k]), k
        assert groups[f"b/{k}"] == pytest.approx(got[k]), k


def _score_a_share(rank: int, init: str, shares: list, groups: list, results) -> None:
    torch.distributed.init_process_group("gloo", init_method=init, rank=rank, world_size=2)
    try:
        results[rank] = radteach_metrics(shares[rank], groups[rank])
    finally:
        torch.distributed.destroy_process_group()


def test_ddp_processes_score_the_frames_of_all_processes(tmp_path):
    # Two processes hold other images and groups (group "b" only on the second): each must give every figure of
    # all four images, as one process scoring them all does.
    one = [([[10, 10, 50, 90]], [False], [([10, 10, 50, 90], 0.9), ([200, 0, 240, 60], 0.8)])]
    shares, groups = [IMAGES[:2], IMAGES[2:] + one], [["a", "a"], ["a", "b"]]
    with torch.multiprocessing.Manager() as manager:
        results = manager.dict()
        torch.multiprocessing.spawn(
            _score_a_share, args=(f"file://{tmp_path / 'store'}", shares, groups, results), nprocs=2, join=True
        )
        first, second = results[0], results[1]
    alone = radteach_metrics(IMAGES + one, groups=["a", "a", "a", "b"])
    assert first == pytest.approx(alone) and second == pytest.approx(alone)
    assert "b/AP" in first  # a group that one process never saw
