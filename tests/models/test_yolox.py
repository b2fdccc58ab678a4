"""YOLOX / RV-YOLOX: output shapes, gradients into both branches, the fusion block, IoU losses by hand,
SimOTA's assignment, decoding with NMS, and a few steps that must lower the loss."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from student_configs import classifier_configs, detector_configs
from torch.nn import functional as F

from radteach.errors import ConfigError
from radteach.models.yolox import YOLOX, RadarAttentionFusion, detect
from radteach.systems.yolox_loss import YoloxLossSettings, box_iou_loss, simota_assign, yolox_loss

CONF = Path(__file__).parents[2] / "conf" / "student"


@pytest.fixture(autouse=True)
def one_thread():
    """These models are tiny: one thread is as fast, and far faster when the cores are shared."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_the_detector_configs_are_found_and_kept_apart_from_the_classifiers():
    assert {p.stem for p in detector_configs()} >= {"yolox", "rv_yolox", "rv_yolox_learned", "rv_yolox_ms"}
    assert not {p.stem for p in classifier_configs()} & {"yolox", "rv_yolox"}


@pytest.mark.parametrize("name", ["yolox", "rv_yolox", "rv_yolox_ms"])
def test_configs_build_and_outputs_have_the_anchor_layout(name):
    model = instantiate(OmegaConf.load(CONF / f"{name}.yaml"), num_classes=2)
    assert model.radar == name.startswith("rv_")
    batch = model.input_spec.dummy_batch(2, free=(240, 320))
    assert set(batch) == ({"image", "radar_image"} if model.radar else {"image"})
    out = model(batch)
    # 240 x 320 is padded to 256 x 320: 32·40 + 16·20 + 8·10 anchor points at strides 8, 16, 32.
    a = 32 * 40 + 16 * 20 + 8 * 10
    assert out["boxes"].shape == (2, a, 4) and out["obj"].shape == (2, a) and out["cls"].shape == (2, a, 2)
    assert out["strides"][:1280].eq(8).all() and out["strides"][-80:].eq(32).all()
    assert out["centres"][0].tolist() == [4.0, 4.0] and out["centres"][-1].tolist() == [304.0, 240.0]


@pytest.mark.parametrize("name", ["rv_yolox", "rv_yolox_ms"])
def test_rv_yolox_gives_finite_gradients_to_both_branches(name):
    torch.manual_seed(0)
    model = instantiate(OmegaConf.load(CONF / f"{name}.yaml"), num_classes=1)
    batch = {"image": torch.rand(2, 3, 64, 96), "radar_image": torch.rand(2, 3, 64, 96)}
    targets = [
        {"boxes": torch.tensor([[10.0, 8.0, 40.0, 60.0]]), "labels": torch.tensor([0])},
        {"boxes": torch.zeros(0, 4), "labels": torch.zeros(0, dtype=torch.long)},
    ]
    yolox_loss(model(batch), targets, YoloxLossSettings())["loss"].backward()
    for name, p in model.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), name
    for branch in ("backbone", "radar_backbone", "fusion", "head"):
        grads = [p.grad.abs().sum() for n, p in model.named_parameters() if n.startswith(branch + ".")]
        assert grads and sum(grads) > 0, branch


def test_fusion_block_is_image_times_radar_attention():
    torch.manual_seed(0)
    block = RadarAttentionFusion(radar_channels=6, hidden=4)
    image, radar = torch.randn(2, 5, 7, 9), torch.randn(2, 6, 7, 9)
    fused = block(image, radar)
    assert fused.shape == image.shape
    w0, b0 = block.w0[0].weight[:, :, 0, 0], block.w0[0].bias
    w1, b1 = block.w1.weight[:, :, 0, 0], block.w1.bias
    hidden = torch.relu(torch.einsum("oc,bchw->bohw", w0, torch.sigmoid(radar)) + b0[None, :, None, None])
    attention = torch.einsum("oc,bchw->bohw", w1, hidden) + b1[None, :, None, None]  # [2, 1, 7, 9]
    torch.testing.assert_close(fused, image * attention)


def test_multi_scale_fusion_concatenates_parallel_convs_of_the_radar_features():
    torch.manual_seed(0)
    block = RadarAttentionFusion(radar_channels=3, hidden=2, kernels=(1, 3, 5))
    assert [c.kernel_size for c in block.w0] == [(1, 1), (3, 3), (5, 5)] and block.w1.in_channels == 6
    image, radar = torch.randn(1, 4, 11, 11), torch.randn(1, 3, 11, 11)
    gate = torch.sigmoid(radar)
    convs = zip(block.w0, (1, 3, 5), strict=True)
    hidden = torch.cat([F.conv2d(gate, c.weight, c.bias, padding=k // 2) for c, k in convs], dim=1)
    attention = F.conv2d(torch.relu(hidden), block.w1.weight, block.w1.bias)
    torch.testing.assert_close(block(image, radar), image * attention)
    # A change of the radar features at one cell reaches the attention 2 cells away (the 5×5 conv), not 3.
    bumped = radar.clone()
    bumped[0, :, 5, 5] += 3.0
    moved = (block.attention(bumped) - block.attention(radar)).abs()[0, 0] > 1e-7
    near = torch.zeros(11, 11, dtype=torch.bool)
    near[3:8, 3:8] = True  # within 2 cells
    ring = near.clone()
    ring[4:7, 4:7] = False  # exactly 2 cells away: only the 5×5 conv sees the bump there
    assert moved[ring].any() and not moved[~near].any()
    with pytest.raises(ConfigError, match="fusion_kernels"):
        RadarAttentionFusion(radar_channels=3, kernels=(1, 2))


def test_a_checkpoint_of_the_single_conv_fusion_block_still_loads():
    block = RadarAttentionFusion(radar_channels=6, hidden=4)
    old = {k.replace("w0.0.", "w0."): v + 1.0 for k, v in block.state_dict().items()}
    assert "w0.weight" in old
    block.load_state_dict(old)
    torch.testing.assert_close(block.w0[0].weight, old["w0.weight"])


def test_camera_only_network_is_the_fused_one_without_the_radar_branch():
    cam, fused = YOLOX(radar=False), YOLOX(radar=True)
    names = {n for n, _ in cam.named_parameters()}
    extra = {n.split(".")[0] for n, _ in fused.named_parameters() if n not in names}
    assert extra == {"radar_backbone", "fusion"} and names <= {n for n, _ in fused.named_parameters()}


def test_iou_losses_on_hand_computed_boxes():
    pred = torch.tensor([[0.0, 0.0, 2.0, 2.0], [0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 4.0, 3.0]])
    target = torch.tensor([[1.0, 1.0, 3.0, 3.0], [2.0, 0.0, 3.0, 1.0], [1.0, 1.0, 4.0, 3.0]])
    # 1: intersection 1, union 4 + 4 − 1 = 7, hull 3 × 3 = 9: IoU 1/7, GIoU 1/7 − 2/9.
    # 2: disjoint, union 2, hull 3 × 1 = 3: IoU 0, GIoU −1/3.   3: identical.
    torch.testing.assert_close(box_iou_loss(pred, target, "iou"), torch.tensor([6 / 7, 1.0, 0.0]))
    torch.testing.assert_close(box_iou_loss(pred, target, "giou"), torch.tensor([1 - (1 / 7 - 2 / 9), 4 / 3, 0.0]))
    with pytest.raises(ConfigError, match="box_loss"):
        YoloxLossSettings(box_loss="l1")


def test_simota_assigns_anchors_inside_and_near_the_box_only():
    # A 4 x 4 grid of stride-8 anchors (centres 4, 12, 20, 28); each predicts the box [cx−6, cy−6, cx+6, cy+6].
    ys, xs = torch.meshgrid(torch.arange(4), torch.arange(4), indexing="ij")
    centres = (torch.stack([xs, ys], -1).reshape(-1, 2).float() + 0.5) * 8
    boxes = torch.cat([centres - 6, centres + 6], dim=1)
    strides = torch.full((16,), 8.0)
    gt = torch.tensor([[0.0, 0.0, 16.0, 16.0]])
    fg, gt_index, iou = simota_assign(
        boxes, torch.zeros(16), torch.zeros(16, 1), centres, strides, gt, torch.tensor([0]), YoloxLossSettings()
    )
    chosen = centres[fg]
    assert 1 <= len(chosen) <= 4 and (chosen < 16).all()  # only the four anchors inside the box can win
    assert gt_index[fg].eq(0).all() and gt_index[~fg].eq(-1).all()
    # Their IoU with the box: a 12 × 12 box at (4..12)² ± 6 against [0, 16]²: inter 10·10, union 144 + 256 − 100.
    torch.testing.assert_close(iou[fg], torch.full((len(chosen),), 100 / 300))


def test_ignored_boxes_train_neither_for_nor_against():
    model = YOLOX(num_classes=1, size="cpu")
    torch.manual_seed(0)
    out = model({"image": torch.rand(1, 3, 64, 64)})
    box = torch.tensor([[8.0, 8.0, 40.0, 56.0]])
    ignored = yolox_loss(
        out, [{"boxes": box, "labels": torch.tensor([0]), "ignore": torch.tensor([True])}], YoloxLossSettings()
    )
    empty = yolox_loss(
        out, [{"boxes": torch.zeros(0, 4), "labels": torch.zeros(0, dtype=torch.long)}], YoloxLossSettings()
    )
    assert ignored["num_fg"] == 0 and ignored["obj"] < empty["obj"]  # no objectness loss inside the box


def test_detect_decodes_clips_and_suppresses_duplicates():
    boxes = torch.tensor([[[10.0, 10.0, 50.0, 90.0], [12.0, 10.0, 52.0, 90.0], [200.0, 5.0, 400.0, 60.0]]])
    out = {"boxes": boxes, "obj": torch.tensor([[3.0, 2.0, 1.0]]), "cls": torch.full((1, 3, 1), 5.0)}
    (det,) = detect(out, (320, 240), score_thresh=0.1, nms_iou=0.5)
    assert det["boxes"].tolist() == [[10.0, 10.0, 50.0, 90.0], [200.0, 5.0, 320.0, 60.0]]
    expected = torch.sigmoid(torch.tensor([3.0, 1.0])) * torch.sigmoid(torch.tensor(5.0))
    torch.testing.assert_close(det["scores"], expected)
    assert det["labels"].tolist() == [0, 0]


def test_a_few_steps_lower_the_loss_of_one_image():
    torch.manual_seed(0)
    model = YOLOX(num_classes=1, size="cpu", radar=True)
    batch = {"image": torch.rand(2, 3, 64, 64), "radar_image": torch.rand(2, 3, 64, 64)}
    targets = [{"boxes": torch.tensor([[8.0, 4.0, 30.0, 60.0]]), "labels": torch.tensor([0])}] * 2
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(12):
        loss = yolox_loss(model(batch), targets, YoloxLossSettings())["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.7 * losses[0]


def test_bad_sizes_are_config_errors():
    with pytest.raises(ConfigError, match="student.size"):
        YOLOX(size="xxl")
    with pytest.raises(ConfigError, match="student.width"):
        YOLOX(width=0.0)
    with pytest.raises(ConfigError, match="radar_image"):
        YOLOX(radar=True)({"image": torch.rand(1, 3, 32, 32)})


def test_rasterize_draws_disks_keeps_the_maximum_and_skips_padding():
    from radteach.models.yolox import rasterize_points

    feats = torch.tensor([[[0.5, 0.1], [0.2, 0.9], [0.7, 0.7]]])  # [1, 3 points, 2 channels]
    pixels = torch.tensor([[[5, 3], [6, 3], [0, 0]]])
    mask = torch.tensor([[True, True, False]])
    img = rasterize_points(feats, pixels, mask, (8, 10), radius=1)
    assert img.shape == (1, 2, 8, 10)
    # radius 1: the centre and its 4 neighbours. Point 0 covers (5,3) (4,3) (6,3) (5,2) (5,4); point 1 (6,3) (5,3)
    # (7,3) (6,2) (6,4); where both reach, each channel keeps the larger value.
    lit = {(int(c), int(r)) for r, c in torch.nonzero(img[0, 0] > 0).tolist()}
    assert lit == {(5, 3), (4, 3), (6, 3), (5, 2), (5, 4), (7, 3), (6, 2), (6, 4)}
    assert img[0, :, 3, 5].tolist() == pytest.approx([0.5, 0.9]) and img[0, :, 3, 4].tolist() == pytest.approx(
        [0.5, 0.1]
    )
    assert img[0, 0, 0, 0] == 0  # the padded point is not drawn
    edge = rasterize_points(feats[:, :1], torch.tensor([[[0, 0]]]), mask[:, :1], (8, 10), radius=1)
    assert int((edge[0, 0] > 0).sum()) == 3  # the disk is cut at the image border


def test_learned_radar_features_train_with_the_detector():
    torch.manual_seed(0)
    model = instantiate(OmegaConf.load(CONF / "rv_yolox_learned.yaml"))
    assert set(model.input_spec.shapes) == {"image", "radar_points", "radar_pixels", "radar_mask"}
    batch = {
        "image": torch.rand(2, 3, 64, 96),
        "radar_points": torch.tensor([[[0.2, 3.0, 0.1, 1.0, 20.0], [0.0, 0.0, 0.0, 0.0, 0.0]]] * 2),
        "radar_pixels": torch.tensor([[[40, 30], [0, 0]]] * 2),
        "radar_mask": torch.tensor([[True, False], [False, False]]),  # the second frame has no radar points
    }
    targets = [{"boxes": torch.tensor([[30.0, 10.0, 50.0, 60.0]]), "labels": torch.tensor([0])}] * 2
    yolox_loss(model(batch), targets, YoloxLossSettings())["loss"].backward()
    for name, p in model.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), name
    assert sum(p.grad.abs().sum() for p in model.point_net.parameters()) > 0
    drawn = model.radar_image(batch)
    assert drawn[0, :, 30, 40].gt(0).all() and not drawn[1].any() and not drawn[0, :, 0, 0].any()
    empty = {
        **batch,
        "radar_points": torch.zeros(2, 0, 5),
        "radar_pixels": torch.zeros(2, 0, 2, dtype=torch.long),
        "radar_mask": torch.zeros(2, 0, dtype=torch.bool),
    }
    assert torch.isfinite(model(empty)["obj"]).all()
    with pytest.raises(ConfigError, match="radar_pixels"):
        model({"image": batch["image"], "radar_points": batch["radar_points"], "radar_mask": batch["radar_mask"]})
    with pytest.raises(ConfigError, match="radar_input"):
        YOLOX(radar=True, radar_input="voxels")
