"""stable-baselines3 on typist's reference-key environment, beside typist's own agents (issue 14's cross-check).

The same environment, states, scenes and episode budget as `typist train --algo dql|ddpg`: the
`"pixels"` state (the learning frame, grey, 40x68), `fit` starts, randomised looks, training episode e
of seed S on scene S * 1_000_000 + e, and at the end a greedy evaluation on the 56 held-out scenes
every typist agent is evaluated on (learning.train.evaluate). SB3's networks are given Table 2's
convolutional trunk as their features extractor, so what differs is the algorithm's implementation:
  DQN   the discretised actions (36), the image and the controller's state (arms pressed, steps used)
        as typist's DQL sees them;
  TD3, DDPG, SAC   the Box(6) actions on the image alone, as typist's DDPG.
Hyperparameters are SB3's defaults except the paper's replay (10,000), batch (64), discount (0.98) and
typist's 300 warm-up steps. Needs the `sb3` extra (`pip install -e '.[sb3]'`).

    python benchmarks/sb3_crosscheck.py --algos dqn td3 sac --episodes 1000 --seed 0 --out sb3.json
    python benchmarks/sb3_crosscheck.py --ours models/dql.eval.csv   # typist's row from its own log
"""
from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from typist.learning.config import load_config
from typist.learning.networks import conv_trunk, trunk_size
from typist.learning.train import evaluate, make_env
from typist.perception.frames import CODE_SHAPE

OURS = {"dqn": "dql", "td3": "ddpg", "ddpg": "ddpg", "sac": "ddpg"}     # the typist agent each compares with


class SB3View(gym.Wrapper):
    """typist's environment as SB3 takes it: an image channel first, the controller's state beside it
    for DQN, and every reset on the next training scene of the run's seed (as learning.train does)."""

    def __init__(self, env: gym.Env, seed: int, with_state: bool):
        super().__init__(env)
        self.with_state, self.episode, self.seed_base = with_state, 0, seed * 1_000_000
        image = gym.spaces.Box(0.0, 1.0, (1, *CODE_SHAPE), np.float32)
        self.observation_space = gym.spaces.Dict({"image": image, "state": gym.spaces.Box(0.0, 1.0, (3,), np.float32)}) \
            if with_state else image

    def reset(self, *, seed=None, options=None):
        self.episode += 1
        obs, info = self.env.reset(seed=self.seed_base + self.episode, options=options)
        return sb3_state(obs, info["controller_state"], self.with_state), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return sb3_state(obs, info["controller_state"], self.with_state), reward, terminated, truncated, info


def sb3_state(obs, controller_state, with_state: bool):
    """typist's observation as SB3's policies take it: the image channel first, and for DQN the
    controller's state beside it."""
    image = np.asarray(obs, np.float32).reshape(1, *CODE_SHAPE)
    return {"image": image, "state": np.asarray(controller_state, np.float32)} if with_state else image


def table2_extractor():
    """Table 2's trunk (two 5x5 stride-2 convolutions, flattened) as an SB3 features extractor; a Dict
    state's vector joins the flattened image."""
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class Table2Trunk(BaseFeaturesExtractor):
        def __init__(self, observation_space: gym.Space):
            extra = observation_space["state"].shape[0] if isinstance(observation_space, gym.spaces.Dict) else 0
            super().__init__(observation_space, trunk_size(1) + extra)
            self.trunk: nn.Module = conv_trunk(1)

        def forward(self, obs):
            if isinstance(obs, dict):
                return torch.cat([self.trunk(obs["image"]), obs["state"]], dim=1)
            return self.trunk(obs)

    return Table2Trunk


class GreedySB3:
    """An SB3 model as a typist agent for learning.train.evaluate (greedy actions)."""
    uses_controller_state = True

    def __init__(self, model, with_state: bool):
        self.model, self.with_state = model, with_state

    def act(self, obs, explore, controller_state):
        action, _ = self.model.predict(sb3_state(obs, controller_state, self.with_state), deterministic=True)
        return int(action) if np.ndim(action) == 0 else np.asarray(action, np.float32)


def run(algo: str, episodes: int, seed: int, per_keyboard: int | None = None) -> dict:
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes
    torch.set_num_threads(1)
    ours = OURS[algo]
    # The learned box's fit starts, as typist's runs it is compared with (dql.yaml now trains from the
    # calibrated start).
    cfg = {**load_config(ours), "start": "fit"}
    with_state = algo == "dqn"
    env = SB3View(make_env(cfg), seed, with_state)
    policy_kwargs = {"features_extractor_class": table2_extractor(), "net_arch": [cfg["critic_hidden"]],
                     "normalize_images": False}          # the states are in [0, 1] already
    cls = {"dqn": sb3.DQN, "td3": sb3.TD3, "ddpg": sb3.DDPG, "sac": sb3.SAC}[algo]
    model = cls("MultiInputPolicy" if with_state else "CnnPolicy", env, buffer_size=cfg["replay_size"],
                batch_size=cfg["batch_size"], gamma=cfg["gamma"], learning_starts=cfg["warmup_steps"], seed=seed,
                verbose=0, policy_kwargs=policy_kwargs)
    start = time.perf_counter()
    model.learn(total_timesteps=episodes * cfg["max_steps"], callback=StopTrainingOnMaxEpisodes(episodes))
    train_s = time.perf_counter() - start
    eval_env = make_env(cfg)
    ev = evaluate(eval_env, GreedySB3(model, with_state), per_keyboard or cfg["eval_per_keyboard"])
    env.close()
    eval_env.close()
    return {"impl": "stable-baselines3 " + sb3.__version__, "algo": algo.upper(), "episodes": env.episode - 1,
            "env_steps": int(model.num_timesteps), "train_s": round(train_s, 1), "seed": seed,
            "success_rate": ev["success_rate"], "mean_error_mm": ev["mean_error_mm"], "per_keyboard": ev["per_keyboard"]}


def ours_row(eval_csv: Path, episodes: int) -> dict:
    """typist's agent at the same budget, from its training log's held-out evaluation."""
    rows = [r for r in csv.DictReader(Path(eval_csv).open()) if int(r["episode"]) <= episodes]
    r = rows[-1]
    algo = eval_csv.name.split(".")[0]            # models/ALGO.eval.csv
    return {"impl": "typist", "algo": algo.upper(), "episodes": int(r["episode"]), "success_rate": float(r["success_rate"]),
            "mean_error_mm": float(r["mean_error_mm"]) if r["mean_error_mm"] else None, "source": str(eval_csv)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--algos", nargs="+", default=["dqn", "td3", "sac"], choices=sorted(OURS))
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ours", nargs="*", default=[], type=Path, help="typist eval logs (*.eval.csv) to show beside")
    ap.add_argument("--eval-per-keyboard", type=int, default=None, help="held-out scenes per keyboard (default: 8, as training)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = [ours_row(p, args.episodes) for p in args.ours]
    for algo in args.algos:
        rows.append(run(algo, args.episodes, args.seed, args.eval_per_keyboard))
        print(json.dumps(rows[-1]), flush=True)
    print(f"\n{'implementation':<26}{'algo':<7}{'episodes':>9}{'held-out success':>18}{'press error mm':>16}")
    for r in rows:
        err = "" if r["mean_error_mm"] is None else f"{r['mean_error_mm']:.2f}"
        print(f"{r['impl']:<26}{r['algo']:<7}{r['episodes']:>9}{r['success_rate']:>17.1%}{err:>16}")
    if args.out:
        Path(args.out).write_text(json.dumps({"rows": rows, "seed": args.seed, "episodes": args.episodes}, indent=1))


if __name__ == "__main__":
    main()
