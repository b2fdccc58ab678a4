"""Faster R-CNN / RCF: both configs build and train on tiny inputs with gradients into both branches, radar boxes
join the RPN's proposals, the per-proposal radar statistics by hand, detections in eval mode, local weights."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from student_configs import detector_configs

from radteach.errors import ConfigError, DataFormatError, MissingWeightsError
from radteach.models.rcf import FasterRCNNDetector, box_doppler_patch, box_point_stats, load_matching

CONF = Path(__file__).parents[2] / "conf" / "student"
H, W = 64, 96


@pytest.fixture(autouse=True)
def one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _batch(n: int = 2) -> dict:
    """Random images and radar images; image 0 has a person, a radar point on it and its radar box."""
    return {
        "image": torch.rand(n, 3, H, W),
        "radar_image": torch.rand(n, 3, H, W) * (torch.rand(n, 1, H, W) > 0.9),
        "radar_points": torch.tensor([[[0.3, 4.0, 0.5, 1.2, 25.0], [0.0, 0.0, 0.0, 0.0, 0.0]]] * n),
        "radar_pixels": torch.tensor([[[40, 30], [0, 0]]] * n),
        "radar_mask": torch.tensor([[True, False]] + [[False, False]] * (n - 1)),
        "radar_boxes": [torch.tensor([[28.0, 8.0, 52.0, 60.0]])] + [torch.zeros(0, 4)] * (n - 1),
        "targets": [{"boxes": torch.tensor([[30.0, 10.0, 50.0, 58.0]]), "labels": torch.tensor([0])}]
        + [{"boxes": torch.zeros(0, 4), "labels": torch.zeros(0, dtype=torch.long)}] * (n - 1),
        "radar_rd": torch.rand(n, 8, 16, 20) * 30,  # 8 frames of 16 Doppler x 20 range bins (0.5 m), dB
        "rd_range_m": torch.arange(20) * 0.5,
    }


def test_the_configs_are_found_as_detectors():
    assert {p.stem for p in detector_configs()} >= {"faster_rcnn", "rcf"}


@pytest.mark.parametrize("name", ["faster_rcnn", "rcf"])
def test_configs_build_and_train_with_finite_losses_and_gradients(name):
    torch.manual_seed(0)
    model = instantiate(OmegaConf.load(CONF / f"{name}.yaml"), num_classes=2)
    assert model.radar == (name == "rcf")
    losses = model.train()(_batch())
    assert set(losses) == {"loss", "rpn_obj", "rpn_box", "cls", "box"} and torch.isfinite(losses["loss"])
    losses["loss"].backward()
    for n, p in model.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), n
    branches = ("backbone", "rpn", "roi_heads", *(("fusion.radar", "fusion.mix") if model.radar else ()))
    for branch in branches:
        assert sum(p.grad.abs().sum() for n, p in model.named_parameters() if n.startswith(branch + ".")) > 0, branch
    dets = model.eval()(_batch())
    assert len(dets) == 2
    for d in dets:
        assert d["boxes"].shape[1] == 4 and len(d["boxes"]) == len(d["scores"]) == len(d["labels"]) <= 100
        assert (d["boxes"][:, 0::2] <= W).all() and (d["boxes"][:, 1::2] <= H).all() and (d["boxes"] >= 0).all()
        assert ((d["labels"] >= 0) & (d["labels"] < 2)).all()  # radteach's classes, not torchvision's background


def test_radar_boxes_join_the_rpn_proposals():
    seen = []
    for radar in (False, True):  # the same weights (no radar feature) and the same inputs
        torch.manual_seed(0)
        model = FasterRCNNDetector(radar=radar, radar_features=False, rpn_post_nms_top_n=(50, 7)).eval()
        model.roi_heads.box_roi_pool.register_forward_pre_hook(lambda m, args: seen.append(args[1]))
        torch.manual_seed(1)
        model.detect(_batch())
    camera, fused = seen
    assert [len(p) for p in fused] == [len(camera[0]) + 1, len(camera[1])] and len(camera[0]) > 0
    torch.testing.assert_close(fused[0][:-1], camera[0])  # the RPN's own proposals, then the radar box
    assert fused[0][-1].tolist() == [28.0, 8.0, 52.0, 60.0]


def test_point_statistics_of_a_box_by_hand():
    boxes = torch.tensor([[0.0, 0.0, 10.0, 10.0], [20.0, 20.0, 30.0, 30.0], [0.0, 0.0, 100.0, 100.0]])
    # Two points in box 0 (and 2): velocities 1 and 3 m/s, ranges 5 and 13 m, SNR 10 and 30 dB; one in box 2 only.
    points = torch.tensor([[3.0, 4.0, 0.0, 1.0, 10.0], [0.0, 12.0, 5.0, 3.0, 30.0], [0.0, 1.0, 0.0, -4.0, 5.0]])
    pixels = torch.tensor([[2, 3], [10, 10], [50, 60]])
    s = box_point_stats(boxes, points, pixels, (5.0, 15.0, 40.0))
    log2 = torch.log(torch.tensor(3.0))
    torch.testing.assert_close(s[0], torch.stack([log2, *torch.tensor([1.0, 2 / 5, 1 / 5, 9 / 15, 30 / 40])]))
    torch.testing.assert_close(s[1], torch.zeros(6))  # no point: zeros
    # box 2: velocities 1, 3, −4 (mean 0, spread √(26/3)), ranges 5, 13, 1 (mean 19/3), SNR max 30
    expect = [torch.log(torch.tensor(4.0)), 1.0, 0.0, (26 / 3) ** 0.5 / 5, 19 / 3 / 15, 30 / 40]
    torch.testing.assert_close(s[2], torch.tensor([float(v) for v in expect]))


def test_micro_doppler_patch_of_a_box_by_hand():
    """The patch is the Doppler profile at the points' mean range (max over the gate), less each frame's median."""
    rd = torch.full((2, 4, 10), 5.0)  # 2 frames, 4 Doppler bins, 10 range bins of 0.5 m; floor 5 dB
    rd[0, 1, 6] = 25.0  # frame 0: a return at 3.0 m, Doppler bin 1
    rd[1, 3, 5] = 45.0  # frame 1: at 2.5 m, Doppler bin 3 (within the 0.5 m gate of 2.75 m)
    rd[1, 2, 9] = 45.0  # frame 1: at 4.5 m, outside the gate
    range_m = torch.arange(10) * 0.5
    boxes = torch.tensor([[0.0, 0.0, 10.0, 10.0], [20.0, 20.0, 30.0, 30.0]])
    points = torch.tensor([[0.0, 2.5, 0.0, 1.0, 10.0], [0.0, 3.0, 0.0, 1.0, 10.0]])  # ranges 2.5, 3.0: mean 2.75
    pixels = torch.tensor([[2, 3], [5, 5]])
    patch = box_doppler_patch(boxes, points, pixels, rd, range_m, gate_m=0.5, db_scale=40.0).reshape(2, 2, 4)
    expect = torch.zeros(2, 4)
    expect[0, 1], expect[1, 3] = 20 / 40, 40 / 40
    torch.testing.assert_close(patch[0], expect)
    torch.testing.assert_close(patch[1], torch.zeros(2, 4))  # no point in the box: zeros


def test_micro_doppler_patches_need_range_doppler_maps():
    model = FasterRCNNDetector(radar=True, radar_doppler_frames=8).eval()
    assert model.input_spec.shapes["radar_rd"] == (8, -1, -1)
    batch = _batch()
    batch["radar_rd"] = batch["radar_rd"][:, :4]
    with pytest.raises(ConfigError, match="radar_rd has 4 frames"):
        model.detect(batch)
    del batch["radar_rd"]
    with pytest.raises(ConfigError, match="batch lacks radar_rd"):
        model.detect(batch)
    with pytest.raises(ConfigError, match="radar_doppler_frames"):
        FasterRCNNDetector(radar=False, radar_doppler_frames=8)


def test_a_few_steps_lower_the_loss_of_one_image():
    torch.manual_seed(0)
    model = FasterRCNNDetector(radar=True).train()
    batch = _batch()
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(10):
        loss = model.losses(batch)["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.7 * losses[0]


def test_bad_settings_and_batches_are_config_errors():
    with pytest.raises(ConfigError, match="student.size"):
        FasterRCNNDetector(size="xxl")
    with pytest.raises(ConfigError, match="student.backbone"):
        FasterRCNNDetector(backbone="vgg16")
    with pytest.raises(ConfigError, match="student.anchor_sizes"):
        FasterRCNNDetector(anchor_sizes=[[16], [32]])
    with pytest.raises(ConfigError, match="radar_proposals and radar_features"):
        FasterRCNNDetector(radar=True, radar_proposals=False, radar_features=False)
    batch = _batch()
    del batch["radar_boxes"]
    with pytest.raises(ConfigError, match="rcf: batch lacks radar_boxes"):
        FasterRCNNDetector(radar=True).eval().detect(batch)


def test_weights_come_from_a_local_file_only(tmp_path):
    with pytest.raises(MissingWeightsError, match="mobilenet_v3_large-8738ca79.pth"):
        FasterRCNNDetector(weights=str(tmp_path / "missing.pth"))
    torch.manual_seed(0)
    source = FasterRCNNDetector(radar=True)
    torch.save(source.state_dict(), tmp_path / "rcf.pth")
    torch.manual_seed(1)
    loaded = FasterRCNNDetector(radar=True, weights=str(tmp_path / "rcf.pth"))
    for (name, a), b in zip(source.state_dict().items(), loaded.state_dict().values(), strict=True):
        assert torch.equal(a, b), name
    torch.save({"other.weight": torch.zeros(3)}, tmp_path / "other.pth")
    with pytest.raises(DataFormatError, match="no tensor fits"):
        load_matching(loaded, tmp_path / "other.pth")


def test_mobilenet_backbone_takes_torchvision_imagenet_weights(tmp_path):
    import torchvision

    imagenet = torchvision.models.mobilenet_v3_large(weights=None).state_dict()  # as the published file lays it out
    torch.save(imagenet, tmp_path / "mobilenet_v3_large-8738ca79.pth")
    model = FasterRCNNDetector(backbone="mobilenet_v3")
    count = load_matching(model, tmp_path / "mobilenet_v3_large-8738ca79.pth")
    features = [k for k in imagenet if k.startswith("features.")]
    assert count == len(features)
    assert torch.equal(model.state_dict()["backbone.body.0.0.weight"], imagenet["features.0.0.weight"])
    losses = model.train().losses(_batch())
    losses["loss"].backward()
    assert torch.isfinite(losses["loss"]) and model.backbone.body["0"][0].weight.grad.abs().sum() > 0


def test_bench_detect_times_both_students(tmp_path):
    import json

    from radteach.bench.detect import main

    out = tmp_path / "bench.json"
    args = ["--students", "faster_rcnn", "rcf", "--threads", "1", "--frames", "1", "--warmup", "0"]
    assert main([*args, "--width", "96", "--height", "64", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["faster_rcnn/frames_per_s"] > 0 and figures["rcf/frames_per_s"] > 0
