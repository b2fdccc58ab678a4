"""The by-file held-out split of the RadHAR training data used in experiments/radhar.md.

    python experiments/radhar_split.py /tmp/radhar/Train /tmp/radhar/split

writes OUT/Train/<activity>/ and OUT/Test/<activity>/ as symbolic links to the files of TRAIN_ROOT: per
activity (sorted), the sorted file names are shuffled with Python's ``random`` seeded once with 2026, and
the first round(20 %) go to Test. It gives 26 test files (5 boxing, 5 jack, 5 jump, 5 squats, 6 walk; 1,426
windows of 60 frames, stride 10) and 105 training files. These are NOT the official test split, which is
kept elsewhere: they only let a by-file held-out estimate be made here. OUT must not exist yet.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path


def split(train_root: Path, out: Path, fraction: float = 0.2, seed: int = 2026) -> dict[str, list[str]]:
    """Make the two symlinked roots; returns the held-out file names per activity."""
    if out.exists():
        raise SystemExit(f"{out}: exists, expected a new folder (nothing is overwritten)")
    random.seed(seed)
    held_out: dict[str, list[str]] = {}
    activities = sorted(p.name for p in train_root.iterdir() if p.is_dir())
    if not activities:
        raise SystemExit(f"{train_root}: no activity folders, expected <root>/<activity>/*.txt")
    for activity in activities:
        names = sorted(p.name for p in (train_root / activity).glob("*.txt"))
        random.shuffle(names)
        k = round(fraction * len(names))
        held_out[activity] = sorted(names[:k])
        for part, chosen in (("Test", names[:k]), ("Train", names[k:])):
            folder = out / part / activity
            folder.mkdir(parents=True)
            for name in chosen:
                (folder / name).symlink_to((train_root / activity / name).resolve())
    return held_out


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    chosen = split(Path(sys.argv[1]), Path(sys.argv[2]))
    print(f"{sum(map(len, chosen.values()))} held-out files:", {a: len(v) for a, v in chosen.items()})
