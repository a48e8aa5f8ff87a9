"""A shipped policy on the trainer's held-out scenes (8 randomised scenes per keyboard, the ones every
agent's training is evaluated on), from any start rule: how a policy trained from one start does from
another (e.g. `fovea.pt`, trained from the `fit` starts, from Eq. 7's).

    python benchmarks/heldout_eval.py --policy fovea --algo fovea --start eq7
    python benchmarks/heldout_eval.py --policy data/eq7-fovea/fovea.pt --algo fovea --config models/eq7/eq7-fovea.yaml \
        --start eq7 --press-threshold 0.8

`--policy` is a name in models/ or a model file; `--config` the config it was trained with (its state);
`--press-threshold` where a DAgger student's press output says "press" (default 0.5); `--episodes`
adds every episode's row (the keys each arm pressed, their errors, its steps). `--seed-base N`
evaluates on scenes N, N+1, ... instead: training picks its best policy on the held-out scenes, so
their figure flatters it; fresh scenes do not. `--policy truth` runs the true-key policy instead (it
reads the simulator's key centres and presses once over the middle third of the key's cap,
`reference_policies.TrueKeyAgent`, as the trainer's test ceiling): the same scenes' ceiling, where a
start too far off for 30 steps of 2 mm fails any policy. `--with MODEL ...` evaluates an ensemble:
the students' raw outputs averaged; `--shift-copies PX` averages each over its image shifted by PX pixels.

Prints one JSON object: success rate, mean press error and success per keyboard.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from typist.learning.config import load_config
from typist.learning.env import STARTS
from typist.learning.networks import to_batch
from typist.learning.reference_policies import TrueKeyAgent
from typist.learning.train import EVAL_SEED_BASE, evaluate, make_agent, make_env
from typist.model_files import load_model, model_path
from typist.policies import POLICY_KIND


class EnsembleAgent:
    """Several students of one config as one, and each over shifted copies of its image: the mean of
    their raw outputs (offset estimates and press outputs) turned into an action as one student turns
    its own. `shift_px` > 0 also shows every student its image moved by -s, 0 and +s pixels along each
    axis (9 copies; the students trained on shifts of up to `augment_shift`, labels unchanged)."""

    def __init__(self, agents, shift_px: int = 0):
        self.agents, self.shift = agents, shift_px

    def _copies(self, x: torch.Tensor) -> torch.Tensor:
        if not self.shift:
            return x
        s, (h, w) = self.shift, x.shape[-2:]
        padded = F.pad(x, (s, s, s, s), mode="replicate")
        return torch.cat([padded[..., s + dy:s + dy + h, s + dx:s + dx + w]
                          for dy in (-s, 0, s) for dx in (-s, 0, s)])

    def act(self, obs, explore):
        first = self.agents[0]
        with torch.no_grad():
            x = self._copies(to_batch(obs, first.in_channels))
            out = np.mean([a.actor(x, None).numpy() for a in self.agents], axis=(0, 1))
        return first.to_action(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policy", required=True, help="a model in models/ (without .pt), a model file, or 'truth'")
    ap.add_argument("--algo", required=True, help="the training config it came from (its state and network)")
    ap.add_argument("--start", choices=STARTS, required=True)
    ap.add_argument("--config", type=Path, help="the config file it was trained with")
    ap.add_argument("--press-threshold", type=float, help="a DAgger student's press threshold (default 0.5)")
    ap.add_argument("--per-keyboard", type=int, default=8)
    ap.add_argument("--episodes", action="store_true", help="every episode's row too")
    ap.add_argument("--with", dest="others", nargs="*", default=[], metavar="MODEL",
                    help="more students of the same config: their outputs averaged with --policy's")
    ap.add_argument("--shift-copies", type=int, default=0, metavar="PX",
                    help="average each student over its image shifted by -PX, 0, +PX pixels (9 copies)")
    ap.add_argument("--seed-base", type=int, default=EVAL_SEED_BASE, help="the first scene's seed")
    args = ap.parse_args()
    cfg = {**load_config(args.algo, args.config), "start": args.start}
    if args.press_threshold is not None:
        cfg["press_threshold"] = args.press_threshold
    if (args.others or args.shift_copies) and cfg.get("travel_input"):
        raise SystemExit("error: --with and --shift-copies average images only; a travel student needs its travel too")
    env = make_env(cfg)
    if args.policy == "truth":
        agent = TrueKeyAgent(env)
    else:
        agents = []
        for name in [args.policy, *args.others]:
            path = Path(name) if name.endswith(".pt") else model_path(f"{name}.pt")
            agents.append(make_agent(cfg, 0))
            agents[-1].policy_module().load_state_dict(load_model(path, POLICY_KIND, "check --policy")["state_dict"])
        agent = EnsembleAgent(agents, args.shift_copies) if args.others or args.shift_copies else agents[0]
    t = time.time()
    ev = evaluate(env, agent, args.per_keyboard, cfg=cfg, episodes=args.episodes, seed_base=args.seed_base)
    print(json.dumps({"policy": args.policy, "with": args.others, "shift_copies": args.shift_copies,
                      "start": args.start, "press_threshold": args.press_threshold, "seed_base": args.seed_base, **ev,
                      "wall_s": round(time.time() - t, 1)}))


if __name__ == "__main__":
    main()
