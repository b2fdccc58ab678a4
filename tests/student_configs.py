"""The conf/student files, split by task: classifiers (logits from a batch) and detectors (``task = "detection"``)."""

from __future__ import annotations

from pathlib import Path

from hydra.utils import get_class
from omegaconf import OmegaConf

STUDENT_DIR = Path(__file__).parents[1] / "conf" / "student"


def _task(path: Path) -> str:
    return getattr(get_class(OmegaConf.load(path)._target_), "task", "classification")


def classifier_configs() -> list[Path]:
    """The classification students' configs (they take ``num_classes`` and ``in_features``)."""
    return [p for p in sorted(STUDENT_DIR.glob("*.yaml")) if _task(p) == "classification"]


def detector_configs() -> list[Path]:
    """The detection students' configs (yolox, rv_yolox, ...): tested in tests/models/test_yolox.py."""
    return [p for p in sorted(STUDENT_DIR.glob("*.yaml")) if _task(p) == "detection"]
