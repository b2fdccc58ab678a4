"""`python -m radteach <task> [args]`: the task table and the error policy.

A user's mistake (any `RadteachError`) prints ``radteach: error: <one line>`` and exits 2; any
other exception is a bug and keeps its traceback. Task modules are imported only when run, so
``--help`` stays fast.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings

from radteach.errors import RadteachError, RadteachWarning, user_error_message

# name → ("module:function", one-line help). Each function takes the remaining argv, returns an exit code.
TASKS: dict[str, tuple[str, str]] = {
    "radar-info": ("radteach.tasks.radar_info:main", "derived values of a TI chirp config (.cfg)"),
    "dsp": ("radteach.tasks.dsp:main", "DCA1000 capture + cfg -> points, clusters, tracks, plots"),
    "sim-capture": ("radteach.tasks.sim_capture:main", "write a synthetic DCA1000 capture of moving targets"),
    "simulate": ("radteach.tasks.simulate:main", "write a simulated session (radar ADC + camera video)"),
    "train": ("radteach.tasks.train:main", "train a student: train +exp=radhar data.train_root=... (Hydra)"),
    "convert-rosbag": ("radteach.tasks.convert:main",
                       "ROS1/ROS2 bag (TI point clouds + images) -> point-cloud session folder"),
    "calibrate": ("radteach.tasks.calibrate:main",
                  "checkerboard images -> camera intrinsics (camera block of calibration.json)"),
    "evaluate-teacher": ("radteach.tasks.evaluate_teacher:main",
                         "camera teacher vs simulator ground truth: AP50, PCK, activity accuracy (Hydra)"),
    "label": ("radteach.tasks.label:main", "radar DSP + camera teacher + labeler: session -> labeled radar folder"),
    "bench": ("radteach.bench:main", "throughput / memory benchmarks: bench dsp|sim|teacher|label|radhar|detect"),
    "validate": ("radteach.tasks.validate:main", "check a session folder: files, schemas, timestamps, frame counts"),
}


def usage() -> str:
    width = max(map(len, TASKS))
    lines = [
        "usage: python -m radteach <task> [args]",
        "",
        "radteach: train mmWave radar models with a camera as the teacher.",
        "",
        "tasks:",
    ]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in TASKS.items()]
    lines += ["", "python -m radteach <task> --help shows a task's arguments."]
    return "\n".join(lines)


RELAUNCHED_TASK = "RADTEACH_TASK"  # the running task's name, inherited by the processes it starts

_PLAIN_FORMAT = warnings.formatwarning


def _format_warning(message, category, filename, lineno, line=None) -> str:
    if issubclass(category, RadteachWarning):
        return f"radteach: warning: {message}\n"
    return _PLAIN_FORMAT(message, category, filename, lineno, line)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    if argv[0] in ("-V", "--version"):
        from radteach import __version__

        print(f"radteach {__version__}")
        return 0
    if argv[0] not in TASKS and RELAUNCHED_TASK in os.environ and "LOCAL_RANK" in os.environ:
        # Lightning starts each further DDP process as `python -m radteach.__main__ <overrides>`, without the
        # task's name: it is the task of the process that started it.
        argv.insert(0, os.environ[RELAUNCHED_TASK])
    name, rest = argv[0], argv[1:]
    if name not in TASKS:
        print(f"radteach: error: unknown task '{name}', expected one of {', '.join(TASKS)}", file=sys.stderr)
        return 2
    module_name, func_name = TASKS[name][0].split(":")
    os.environ[RELAUNCHED_TASK] = name
    warnings.formatwarning = _format_warning  # type: ignore[assignment]
    try:
        func = getattr(importlib.import_module(module_name), func_name)
        return int(func(rest) or 0)
    except (RadteachError, OSError) as exc:
        message = user_error_message(exc)
        if message is None:
            raise
        print(f"radteach: error: {message}", file=sys.stderr)
        return 2
