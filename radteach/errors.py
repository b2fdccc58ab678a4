"""User-facing errors: one line saying where, what was found and what was expected.

`python -m radteach` prints ``radteach: error: <message>`` and exits 2 for any of these and for a full disk
(`user_error_message`); every other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import errno


class RadteachError(Exception):
    """Base class of every error caused by the user's input."""


class ConfigError(RadteachError):
    """A configuration (TI .cfg, Hydra config, settings value) is wrong."""


class DataFormatError(RadteachError):
    """A data file does not have the expected format or size."""


class MissingWeightsError(RadteachError):
    """A model's local weights file is missing."""


class RadteachWarning(UserWarning):
    """Harmless but noteworthy input (unknown TI command, dropped partial frame, lost packets)."""


def user_error_message(exc: BaseException) -> str | None:
    """The one-line message of an error the user can act on: a `RadteachError`, or a full disk (its traceback would
    say nothing more); None for anything else, a bug."""
    if isinstance(exc, RadteachError):
        return str(exc)
    if isinstance(exc, OSError) and exc.errno == errno.ENOSPC:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}no space left on the device, expected room to write (cached sessions can go: they come back)"
    return None
