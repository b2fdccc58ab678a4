"""YOLOX's training loss with a readable SimOTA assignment (Ge et al. 2021, "YOLOX", section 2.1).

Assignment, per image (`simota_assign`):

1. candidates: anchor points whose centre lies inside a ground-truth box or within
   ``center_radius`` strides of its centre (YOLOX's centre sampling);
2. cost of anchor a for box g: ``BCE(√(p_cls · p_obj), 1) + iou_weight · (−log IoU(pred_a, g))``,
   plus a large constant where a is not both inside g and near its centre;
3. dynamic k: box g takes the ``k_g = max(1, ⌊Σ top-10 IoU⌋)`` candidates of lowest cost;
4. an anchor claimed by several boxes keeps the one of lowest cost.

Simplifications against the official code: one class-cost term for all classes (the box's own class
only), no L1 loss in the last epochs, no mosaic / mixup (those belong to the data, not the loss).

Loss: BCE on the objectness of every anchor (target 1 for the assigned ones, 0 elsewhere; anchors
whose centre lies in an ``ignore`` box and that are not assigned get no objectness loss), BCE on the
class logits of the assigned anchors (target: one-hot × the IoU of the prediction, YOLOX's
IoU-aware target), and an IoU or GIoU loss on their boxes; all divided by the number of assigned
anchors, the box term weighted by ``box_weight`` (YOLOX's 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torchvision
from torch.nn import functional as F

from radteach.errors import ConfigError

BOX_LOSSES = ("iou", "giou")
_OUTSIDE_COST = 1e5


@dataclass
class YoloxLossSettings:
    """center_radius: centre-sampling radius (strides); topk: IoUs summed for dynamic k; iou_weight: of
    the IoU cost; box_weight: of the box loss; box_loss: ``iou`` (1 − IoU) or ``giou`` (1 − GIoU)."""

    center_radius: float = 2.5
    topk: int = 10
    iou_weight: float = 3.0
    box_weight: float = 5.0
    box_loss: str = "giou"

    def __post_init__(self) -> None:
        if self.box_loss not in BOX_LOSSES:
            raise ConfigError(f"system.loss.box_loss is {self.box_loss!r}, expected one of {', '.join(BOX_LOSSES)}")
        if self.center_radius <= 0 or self.topk < 1:
            raise ConfigError(
                f"system.loss center_radius / topk are {self.center_radius} / {self.topk}, expected > 0 / >= 1"
            )


def box_iou_loss(pred: torch.Tensor, target: torch.Tensor, kind: str = "giou") -> torch.Tensor:
    """Elementwise ``1 − IoU`` (kind ``iou``) or ``1 − GIoU`` (``giou``) of boxes [N, 4] (x0, y0, x1, y1) → [N]."""
    if kind == "giou":
        return torchvision.ops.generalized_box_iou_loss(pred, target, reduction="none")
    if kind != "iou":
        raise ConfigError(f"box loss is {kind!r}, expected one of {', '.join(BOX_LOSSES)}")
    lt = torch.maximum(pred[:, :2], target[:, :2])
    rb = torch.minimum(pred[:, 2:], target[:, 2:])
    inter = (rb - lt).clamp_min(0).prod(dim=1)
    area = lambda b: (b[:, 2:] - b[:, :2]).clamp_min(0).prod(dim=1)  # noqa: E731
    return 1 - inter / (area(pred) + area(target) - inter).clamp_min(1e-9)


def _inside(centres: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
    """bool [G, A]: anchor centre a lies strictly inside box g."""
    x, y = centres[None, :, 0], centres[None, :, 1]
    return (x > boxes[:, None, 0]) & (x < boxes[:, None, 2]) & (y > boxes[:, None, 1]) & (y < boxes[:, None, 3])


@torch.no_grad()
def simota_assign(
    boxes: torch.Tensor,
    obj: torch.Tensor,
    cls: torch.Tensor,
    centres: torch.Tensor,
    strides: torch.Tensor,
    gt_boxes: torch.Tensor,
    gt_labels: torch.Tensor,
    settings: YoloxLossSettings,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One image's assignment (module docstring).

    boxes [A, 4] predicted (px), obj [A] and cls [A, C] logits, centres [A, 2], strides [A]; gt_boxes
    [G, 4], gt_labels [G] int64. Returns ``fg`` bool [A], ``gt_index`` int64 [A] (the assigned box, −1
    elsewhere) and ``iou`` float [A] (of the prediction with its box, 0 elsewhere).
    """
    A, G = len(boxes), len(gt_boxes)
    fg = torch.zeros(A, dtype=torch.bool, device=boxes.device)
    gt_index = torch.full((A,), -1, dtype=torch.long, device=boxes.device)
    iou_out = torch.zeros(A, device=boxes.device)
    if G == 0:
        return fg, gt_index, iou_out
    in_box = _inside(centres, gt_boxes)
    gt_centre = (gt_boxes[:, :2] + gt_boxes[:, 2:]) / 2
    radius = settings.center_radius * strides
    in_centre = ((centres[None] - gt_centre[:, None]).abs() < radius[None, :, None]).all(dim=-1)
    candidate = (in_box | in_centre).any(dim=0)
    cand = candidate.nonzero(as_tuple=True)[0]
    if cand.numel() == 0:
        return fg, gt_index, iou_out
    ious = torchvision.ops.box_iou(gt_boxes, boxes[cand].float())  # [G, Ac]
    p = (torch.sigmoid(cls[cand].float()) * torch.sigmoid(obj[cand].float())[:, None]).sqrt()  # [Ac, C]
    p_gt = p[:, gt_labels].T.clamp(1e-6, 1 - 1e-6)  # [G, Ac]: probability of each box's class
    cls_cost = F.binary_cross_entropy(p_gt, torch.ones_like(p_gt), reduction="none")
    both = in_box[:, cand] & in_centre[:, cand]
    cost = cls_cost + settings.iou_weight * -torch.log(ious + 1e-8) + _OUTSIDE_COST * (~both)
    k = ious.topk(min(settings.topk, cand.numel()), dim=1).values.sum(dim=1).int().clamp(min=1)
    matching = torch.zeros_like(cost, dtype=torch.bool)
    for g in range(G):
        matching[g, cost[g].topk(int(k[g]), largest=False).indices] = True
    claimed = matching.sum(dim=0)
    if (claimed > 1).any():  # keep the cheapest box for anchors claimed twice
        multi = claimed > 1
        best = cost[:, multi].argmin(dim=0)
        matching[:, multi] = False
        matching[best, multi.nonzero(as_tuple=True)[0]] = True
    pos = matching.any(dim=0)
    which = matching[:, pos].float().argmax(dim=0)
    idx = cand[pos]
    fg[idx] = True
    gt_index[idx] = which
    iou_out[idx] = ious[which, pos.nonzero(as_tuple=True)[0]]
    return fg, gt_index, iou_out


def yolox_loss(
    out: dict[str, torch.Tensor], targets: list[dict[str, torch.Tensor]], settings: YoloxLossSettings
) -> dict[str, torch.Tensor]:
    """The YOLOX loss of a batch.

    out: `radteach.models.yolox.YOLOX`'s output. targets: per image ``boxes`` [G, 4] (px), ``labels``
    [G] int64 and optionally ``ignore`` [G] bool. Returns ``loss``, ``obj``, ``cls``, ``box`` and
    ``num_fg`` (assigned anchors in the batch).
    """
    boxes, obj, cls = out["boxes"].float(), out["obj"].float(), out["cls"].float()
    centres, strides = out["centres"], out["strides"]
    B, A, C = cls.shape
    obj_target = torch.zeros(B, A, device=obj.device)
    obj_weight = torch.ones(B, A, device=obj.device)
    cls_pred, cls_target, box_pred, box_target = [], [], [], []
    for b, t in enumerate(targets):
        gt, labels = t["boxes"].float(), t["labels"].long()
        ignore = t.get("ignore")
        if ignore is not None and ignore.any():
            obj_weight[b, _inside(centres, gt[ignore]).any(dim=0)] = 0.0
            gt, labels = gt[~ignore], labels[~ignore]
        fg, gt_index, iou = simota_assign(boxes[b], obj[b], cls[b], centres, strides, gt, labels, settings)
        obj_target[b, fg] = 1.0
        obj_weight[b, fg] = 1.0
        if fg.any():
            cls_pred.append(cls[b, fg])
            cls_target.append(F.one_hot(labels[gt_index[fg]], C).float() * iou[fg, None])
            box_pred.append(boxes[b, fg])
            box_target.append(gt[gt_index[fg]])
    num_fg = sum(len(p) for p in box_pred)
    norm = max(float(num_fg), 1.0)
    loss_obj = (F.binary_cross_entropy_with_logits(obj, obj_target, reduction="none") * obj_weight).sum() / norm
    if num_fg:
        loss_cls = (
            F.binary_cross_entropy_with_logits(torch.cat(cls_pred), torch.cat(cls_target), reduction="sum") / norm
        )
        loss_box = box_iou_loss(torch.cat(box_pred), torch.cat(box_target), settings.box_loss).sum() / norm
    else:
        loss_cls = loss_box = cls.sum() * 0.0 + boxes.sum() * 0.0
    return {
        "loss": settings.box_weight * loss_box + loss_obj + loss_cls,
        "obj": loss_obj.detach(),
        "cls": loss_cls.detach(),
        "box": loss_box.detach(),
        "num_fg": torch.tensor(float(num_fg)),
    }
