"""Local weights files: one ``.pt`` per network with its constructor arguments, never downloaded.

A file holds ``{"format": "radteach-weights-1", "model": "<module>:<Class>", "kwargs": {...},
"state_dict": {...}, "meta": {...}}`` and is read with ``torch.load(weights_only=True)``, so loading
one never runs code. The networks radteach trains itself (the synthetic teacher) ship in
``radteach/weights/``; `PACKAGE_WEIGHTS` is that folder.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import torch
from torch import nn

from radteach.errors import DataFormatError, MissingWeightsError

FORMAT = "radteach-weights-1"
PACKAGE_WEIGHTS = Path(__file__).resolve().parent.parent / "weights"


def resolve_weights(path: str | Path) -> Path:
    """An absolute path, a path relative to the working directory, or a bare name in `PACKAGE_WEIGHTS`."""
    p = Path(path).expanduser()
    if p.is_absolute() or p.exists():
        return p
    packaged = PACKAGE_WEIGHTS / p
    return packaged if packaged.exists() else p


def require_file(path: str | Path, what: str, how: str) -> Path:
    """The resolved path, or a `MissingWeightsError` naming ``what`` it should hold and ``how`` to get it."""
    p = resolve_weights(path)
    if not p.is_file():
        raise MissingWeightsError(f"{what}: weights file {p} not found; {how}")
    return p


def save_weights(
    model: nn.Module, path: str | Path, kwargs: dict[str, Any], meta: dict[str, Any] | None = None
) -> Path:
    """Write ``model``'s state and the ``kwargs`` that rebuild it; refuses to overwrite an existing file."""
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"{path}: exists; radteach never overwrites a file")
    path.parent.mkdir(parents=True, exist_ok=True)
    cls = type(model)
    blob = {
        "format": FORMAT,
        "model": f"{cls.__module__}:{cls.__qualname__}",
        "kwargs": dict(kwargs),
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "meta": dict(meta or {}),
    }
    with open(path, "xb") as f:
        torch.save(blob, f)
    return path


def load_weights(
    path: str | Path, what: str, how: str, expected: type[nn.Module] | None = None
) -> tuple[nn.Module, dict]:
    """Rebuild the network saved by `save_weights`, in ``eval()`` mode; returns ``(model, meta)``.

    what / how: for the error when the file is missing (what the file is, how to make or get it).
    expected: the class the file must hold (a `DataFormatError` otherwise).
    """
    p = require_file(path, what, how)
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many types for a corrupt file
        raise DataFormatError(f"{p}: not a readable weights file ({type(e).__name__}: {e})") from e
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise DataFormatError(f"{p}: not a radteach weights file (expected format {FORMAT!r})")
    module, _, name = str(blob["model"]).partition(":")
    if not module.startswith("radteach."):
        raise DataFormatError(f"{p}: model {blob['model']!r} is not a radteach network")
    cls = getattr(importlib.import_module(module), name)
    if expected is not None and not issubclass(cls, expected):
        raise DataFormatError(f"{p}: holds a {cls.__name__}, expected a {expected.__name__}")
    model = cls(**blob["kwargs"])
    model.load_state_dict(blob["state_dict"])
    model.eval()
    return model, dict(blob.get("meta", {}))
