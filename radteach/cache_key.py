"""Cache names from settings: 12 hex digits of the SHA-256 of their sorted JSON.

An option added after cache entries existed enters the key only away from its neutral value (the value
that leaves the output as it was), so the entries made before the option keep their names.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
from collections.abc import Mapping
from pathlib import Path
from typing import Any


def without_neutral(settings: Mapping[str, Any], neutral: Mapping[str, Any]) -> dict[str, Any]:
    """``settings`` without the entries equal to their value in ``neutral`` (nested dicts follow nested dicts)."""
    out = {}
    for key, value in settings.items():
        if key in neutral:
            if isinstance(neutral[key], Mapping) and isinstance(value, Mapping):
                value = without_neutral(value, neutral[key])
            elif value == neutral[key]:
                continue
        out[key] = value
    return out


def settings_key(settings: Mapping[str, Any], neutral: Mapping[str, Any] | None = None) -> str:
    """12 hex digits of the SHA-256 of ``settings`` (less ``neutral`` entries) as sorted JSON."""
    blob = json.dumps(without_neutral(settings, neutral or {}), sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def partial_path(final: Path) -> Path:
    """A private scratch name beside ``final`` for writing it before the rename that publishes it.

    Host and process id make it unique among processes sharing the cache, also on a cluster's shared disk.
    """
    return final.with_name(f".partial-{final.name}-{socket.gethostname()}-{os.getpid()}")
