"""`radteach validate DIR [--all]`: check a session folder (format: data_schema/session/README.md).

Prints ``DIR: valid session (...)`` and exits 0, or ``radteach: error: <first problem>`` on stderr
and exits 2; ``--all`` prints every problem found, one per line. Harmless oddities (unknown keys,
a frame rate that disagrees with the cfg) are printed as warnings and do not fail the check.
"""

from __future__ import annotations

import argparse
import sys

from radteach.io.session import Session, load_session, validate_session


def summary(session: Session) -> str:
    """One line describing a valid session."""
    width, height = session.camera_size
    tags = ", ".join(session.environment_tags) or "none"
    gt = ", ground truth" if session.meta.get("ground_truth") is not None else ""
    kind = "simulated" if session.simulated else "real"
    span = float(session.radar_times[-1] - session.radar_times[0]) if session.num_radar_frames > 1 else 0.0
    capture = session.lvds_order if session.adc_paths else "no capture: camera-only"
    return (
        f"radar {session.num_radar_frames} frames ({capture}, {span:.3g} s), "
        f"camera {session.num_camera_frames} frames {width}x{height}, {kind}{gt}, tags: {tags}"
    )


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="radteach validate", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="session folder (holding session.json)")
    parser.add_argument("--all", action="store_true", help="list every problem, not only the first")
    args = parser.parse_args(argv)
    if args.all:
        problems = validate_session(args.dir)
        if problems:
            for problem in problems:
                print(f"radteach: error: {problem}", file=sys.stderr)
            return 2
    session = load_session(args.dir)  # raises DataFormatError with the first problem
    print(f"{args.dir}: valid session ({summary(session)})")
    return 0
