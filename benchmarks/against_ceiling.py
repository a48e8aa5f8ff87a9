"""A policy's held-out episodes against the true-key policy's on the same scenes: how much of what it
misses any policy would miss (a start too far off for 30 steps of 2 mm), and what the rest are.

    python benchmarks/heldout_eval.py --policy models/eq7/fovea-seen-offset.pt --algo fovea \
        --config models/eq7/eq7-fovea-seen-offset.yaml --start eq7 --seed-base 910000000 --per-keyboard 16 \
        --episodes > student.json
    python benchmarks/heldout_eval.py --policy truth --algo fovea --config models/eq7/eq7-fovea-seen-offset.yaml \
        --start eq7 --seed-base 910000000 --per-keyboard 16 --episodes > truth.json
    python benchmarks/against_ceiling.py student.json truth.json

Prints one JSON object: success on all scenes, the ceiling, success on the scenes the true-key policy
completes, and the misses there by kind (an arm on another key, an arm that never pressed).
"""
from __future__ import annotations

import argparse
import json
from collections import Counter

from typist.learning.train import against_ceiling, reachable_episodes

REFERENCE = {"left": "a", "right": "l"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("policy", help="heldout_eval.py --episodes output of the policy")
    ap.add_argument("truth", help="the same with --policy truth, on the same scenes")
    args = ap.parse_args()
    policy, truth = (json.load(open(p)) for p in (args.policy, args.truth))
    if "episodes" not in policy or "episodes" not in truth:
        raise SystemExit("error: both files need heldout_eval.py's --episodes rows")
    try:
        figures, feasible = against_ceiling(policy, truth), reachable_episodes(policy, truth)
    except ValueError:
        raise SystemExit("error: the two files are not of the same scenes (--seed-base, --per-keyboard)") from None
    rows = policy["episodes"]
    kinds: Counter = Counter()
    for e in feasible:
        if e["success"]:
            continue
        for arm, key in REFERENCE.items():
            got = e[f"pressed_{arm}"]
            if got != key:
                kinds[f"{arm} {'never pressed' if got is None else 'on another key'}"] += 1
    print(json.dumps({"policy": policy.get("policy"), "seed_base": policy.get("seed_base"), "scenes": len(rows),
                      "success_rate": round(sum(e["success"] for e in rows) / len(rows), 4),
                      **{k: None if v is None else round(v, 4) for k, v in figures.items()},
                      "misses_where_reachable": sum(not e["success"] for e in feasible),
                      "missed_arms": dict(kinds)}))


if __name__ == "__main__":
    main()
