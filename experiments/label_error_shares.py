"""Where the labeler's wrong labels come from, per environment, from prepared sessions (diagnosis only).

    python experiments/label_error_shares.py /tmp/lead/c4/prepared [--seeds 0-39]

Per environment, over its prepared session folders (`tasks.prepare_sessions`: labels.npz, truth.npz,
eval.json), the shares of the labeled radar rows that have no true person within 0.6 m, that are associated
with a camera track of another person (person present), and whose label is not their person's true activity
(person present), beside the label accuracy. Ground truth is read here only to measure.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from radteach.eval.label_truth import summarise_label_counts


def shares(prepared: Path, seeds: range | None = None) -> dict[str, dict[str, float]]:
    """{environment: {share name: value}} over the prepared folders ``<env>_seed<k>_...`` under ``prepared``."""
    counts: dict[str, Counter] = defaultdict(Counter)
    evaluations: dict[str, list[dict[str, float]]] = defaultdict(list)
    for folder in sorted(prepared.iterdir()):
        env, _, rest = folder.name.partition("_seed")
        if not rest or (seeds is not None and int(rest.split("_")[0]) not in seeds):
            continue
        evaluations[env].append(json.loads((folder / "eval.json").read_text())["labels"])
        with np.load(folder / "truth.npz") as truth, np.load(folder / "labels.npz") as labels:
            labeled = labels["label"] >= 0
            present = labeled & (truth["person"] >= 0)
            c = counts[env]
            c["labeled"] += int(labeled.sum())
            c["no_person"] += int((labeled & (truth["person"] < 0)).sum())
            c["wrong_label"] += int((present & (labels["label"] != truth["activity"])).sum())
    out = {}
    for env, c in counts.items():
        if not c["labeled"]:
            continue
        labeler = summarise_label_counts(evaluations[env])  # the labeler's own metrics from the same counts
        no_person = c["no_person"] / c["labeled"]
        out[env] = {
            "labeled_rows": c["labeled"],
            "no_person": no_person,
            "wrong_association": 1.0 - labeler["label/assoc_precision"] - no_person,
            "wrong_label_person_present": c["wrong_label"] / c["labeled"],
            "label_acc": labeler["label/label_acc"],
        }
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("prepared", type=Path, help="the cache's prepared/ folder")
    parser.add_argument("--seeds", help="only these session seeds, e.g. 0-39")
    args = parser.parse_args()
    picked = None
    if args.seeds:
        lo, _, hi = args.seeds.partition("-")
        picked = range(int(lo), int(hi or lo) + 1)
    for env, row in shares(args.prepared, picked).items():
        print(env, " ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
