"""User-facing errors: a full disk is one line naming the file, like a `RadteachError`; other failures stay bugs."""

from __future__ import annotations

import errno

import pytest

from radteach.config import run_hydra_task
from radteach.errors import ConfigError, user_error_message


def test_a_full_disk_and_a_user_error_have_one_line_messages_and_a_bug_has_none():
    full = OSError(errno.ENOSPC, "No space left on device", "/cache/indoor_normal_seed3/radar.bin")
    message = user_error_message(full)
    assert message.startswith("/cache/indoor_normal_seed3/radar.bin: no space left on the device")
    assert "\n" not in message
    assert user_error_message(ConfigError("sim.fps: 0, expected > 0")) == "sim.fps: 0, expected > 0"
    assert user_error_message(OSError(errno.EACCES, "Permission denied")) is None
    assert user_error_message(ValueError("a bug")) is None


def test_a_hydra_task_that_fills_the_disk_exits_2_with_one_line(tmp_path, capsys):
    def task(cfg):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "x.npz"))

    with pytest.raises(SystemExit) as stop:
        run_hydra_task("train", task, [f"hydra.run.dir={tmp_path / 'run'}", "hydra.output_subdir=null"])
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"radteach: error: {tmp_path / 'x.npz'}: no space left on the device, expected room to write "
        "(cached sessions can go: they come back)"
    )


@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="needs Linux's /dev/full (always full)")
def test_a_capture_written_to_a_full_disk_names_its_file():
    import numpy as np

    from radteach.io.dca1000 import write_frames

    cube = np.ones((2, 4, 1, 4, 64), np.complex64)
    with pytest.raises(OSError) as failed:
        write_frames("/dev/full", cube, order="IQIQ")
    assert user_error_message(failed.value).startswith("/dev/full: no space left on the device")
