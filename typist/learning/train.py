"""Training a reference-key agent in `typist/ReferenceKeys-v0`, with a log, checkpoints and resume.

Episode e of a run with seed S resets the environment with seed S * 1_000_000 + e, so the scenes a run
trains on are fixed by its seed. Every `eval_every` episodes the greedy policy (no exploration) runs on
the same held-out scenes for every algorithm (`EVAL_SEED_BASE` + k, `eval_per_keyboard` per keyboard);
the shipped policy is the one with the best held-out success (ties: lower press error), and "episodes to
96%" is the first evaluation that reached 96%. Picking the best of many evaluations on the same scenes
flatters it, so after the last episode the shipped policy also runs once on `test_per_keyboard` fresh
scenes per keyboard (`TEST_SEED_BASE` + k), which nothing in training has seen or chosen by: its
unbiased figure. Beside it the true-key policy runs on the same scenes (`reference_policies.
TrueKeyAgent`): their ceiling (a start too far off for the episode's steps fails any policy), and the
policy's success on the scenes it completes ("where reachable").

Files, for a model path `models/hddpg.pt`: `models/hddpg.csv` (one row per episode), `models/hddpg.eval.csv`
(one row per evaluation), `models/hddpg.test.csv` (the shipped policy on the test scenes), and
`models/hddpg.ckpt/` (agent, optimisers and replay memory, for --resume;
not shipped). A DAgger student (`fovea`) also writes `models/fovea.fit.csv`: one row per iteration, its
mean loss over that iteration's updates and the states it was fitted on.
"""
from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from ..keyboard import BUILTIN_NAMES
from ..model_files import save_model
from ..policies import POLICY_KIND
from ..robot_model import ARMS
from .config import load_config
from .ddpg import DDPGAgent
from .distill import OFFSET_SETTINGS, DistillAgent
from .dql import DQLAgent
from .env import ReferenceKeysEnv
from .observation import CONTROLLER_STATE_SIZE, observation_shape
from .reference_policies import TrueKeyAgent, TrueKeyPolicy
from .replay import ReplayBuffer
from .reward import TOGETHER, progress
from .wrappers import DiscreteActions

EVAL_SEED_BASE = 900_000_000     # the held-out scenes training picks its best policy on
TEST_SEED_BASE = 910_000_000     # the test scenes: the shipped policy's figure, after training
GOAL_SUCCESS = 0.96
LOG_FIELDS = ("episode", "seed", "keyboard", "reward", "steps", "success", "error_left_mm", "error_right_mm",
              "mean_error_mm", "start_error_mm", "noise", "wall_s")


AGENTS = {"ddpg": DDPGAgent, "dql": DQLAgent, "distill": DistillAgent}


def make_agent(cfg: dict, seed: int):
    return AGENTS[cfg["agent"]](cfg, seed)


def make_env(cfg: dict, keyboards=None):
    env = ReferenceKeysEnv(keyboards, observation=cfg["observation"], randomize=cfg["randomize"],
                           yaw_range_deg=cfg["yaw_range_deg"], start=cfg["start"], max_steps=cfg["max_steps"],
                           together_bonus=cfg.get("together_bonus", TOGETHER),
                           reward_min_mm=cfg.get("reward_min_distance_mm", 1.0),
                           reward_per_arm=bool(cfg.get("reward_per_arm", False)))
    return DiscreteActions(env) if cfg["agent"] == "dql" else env


def progress_reward(before: np.ndarray, after: np.ndarray, per_cm: float) -> float:
    """`reward.progress` from two `teacher_state`s (per arm: the true fingertip's offset from its key in
    cm, x and y, then whether it has pressed): over the arms that had not pressed before the step."""
    b, a = np.asarray(before).reshape(len(ARMS), 3), np.asarray(after).reshape(len(ARMS), 3)
    open_arms = [i for i in range(len(ARMS)) if not b[i, 2]]
    return progress({ARMS[i]: float(np.hypot(*b[i, :2])) for i in open_arms},
                    {ARMS[i]: float(np.hypot(*a[i, :2])) for i in open_arms}, per_cm)


def run_episode(env, agent, seed: int, explore: bool, keyboard: str | None = None,
                on_step: Callable | None = None, teacher: Callable[[], np.ndarray] | None = None,
                reuse_start: bool = False) -> dict:
    """One episode; `on_step(obs, action, reward, next_obs, terminated, over, info, next_info)` sees
    every transition. With a `teacher`, its actions drive the episode instead of the agent's (a
    demonstration, for the replay). `reuse_start`: the scene of the last episode again, from the
    calibrated start it computed (ReferenceKeysEnv's options["reuse_start"])."""
    options = {**({"keyboard": keyboard} if keyboard else {}), **({"reuse_start": True} if reuse_start else {})}
    obs, info = env.reset(seed=seed, options=options or None)
    start_err = float(np.mean(list(info["start_error_mm"].values())))
    total, over = 0.0, False
    labels = explore and hasattr(agent, "observe")       # the distilled student learns from every state
    if labels and hasattr(agent, "label_views"):
        agent.label_views(env)
    # What the agent takes beside the image, if anything: DQL the controller's state, a student its travel.
    side_key = ("controller_state" if getattr(agent, "uses_controller_state", False)
                else getattr(agent, "side_state_key", None))
    while not over:
        if labels:
            agent.observe(obs, info[getattr(agent, "teacher_key", "critic_state")],
                          info[side_key] if side_key else None)
        if teacher is not None:
            action = teacher()
        elif side_key:
            action = agent.act(obs, explore, info[side_key])
        else:
            action = agent.act(obs, explore)
        nxt, reward, terminated, truncated, next_info = env.step(action)
        over = terminated or truncated
        total += reward
        if on_step:
            on_step(obs, action, reward, nxt, terminated, over, info, next_info)
        obs, info = nxt, next_info
    errs = info["press_error_mm"]
    found = [e for e in errs.values() if e is not None]
    return {"keyboard": info["keyboard"], "reward": total, "steps": info["steps"], "success": bool(info["success"]),
            "error_left_mm": errs["left"], "error_right_mm": errs["right"],
            "mean_error_mm": float(np.mean(found)) if found else None, "start_error_mm": start_err,
            "pressed_left": info["pressed"]["left"], "pressed_right": info["pressed"]["right"]}


def evaluate(env, agent, per_keyboard: int, keyboards=BUILTIN_NAMES, pool=None, cfg: dict | None = None,
             episodes: bool = False, seed_base: int = EVAL_SEED_BASE) -> dict:
    """Greedy episodes on the held-out scenes: success rate and mean press error, overall and per keyboard
    (and with `episodes`, every episode's row: its seed, the keys each arm pressed, their errors).
    `seed_base`: other scenes than the held-out ones training picks its best policy on.
    With a `pool` (scaleout.trial_pool: local processes or Ray), the episodes are fanned out to its
    workers, each with its own environment for `cfg` and a copy of the agent's policy: greedy episodes
    on fixed scenes, so the rows are the ones this process would give. `agent` may be a
    `TrueKeyAgent`: the scenes' ceiling (in the Box(6) actions, whatever the agent's action space)."""
    scenes = [(seed_base + k, kb) for kb in keyboards for k in range(per_keyboard)]
    rows = [r for r, _ in _scene_rows(env, agent, scenes, pool, cfg, ceiling=False)]
    return _summary(scenes, rows, keyboards, episodes)


def evaluate_with_ceiling(env, agent, per_keyboard: int, keyboards=BUILTIN_NAMES, pool=None,
                          cfg: dict | None = None, seed_base: int = EVAL_SEED_BASE) -> tuple[dict, dict]:
    """`evaluate(..., episodes=True)` of `agent` and of the true-key policy (the scenes' ceiling) on the
    same scenes, the ceiling's episode of each scene right after the agent's in the same environment,
    from the start that episode computed (a calibrated start is not computed twice)."""
    scenes = [(seed_base + k, kb) for kb in keyboards for k in range(per_keyboard)]
    pairs = _scene_rows(env, agent, scenes, pool, cfg, ceiling=True)
    return (_summary(scenes, [r for r, _ in pairs], keyboards, True),
            _summary(scenes, [c for _, c in pairs], keyboards, True))


def _scene_rows(env, agent, scenes, pool, cfg, ceiling: bool) -> list[tuple[dict, dict | None]]:
    """Each scene's greedy episode of `agent` (and with `ceiling`, the true-key policy's after it), here or
    in `pool`'s workers."""
    if pool is not None:
        weights = (None if isinstance(agent, TrueKeyAgent)
                   else {k: v.detach().clone() for k, v in agent.policy_module().state_dict().items()})
        n = len(scenes)
        return list(pool.map(_greedy_episode, [cfg] * n, [weights] * n, *zip(*scenes), [ceiling] * n))
    if isinstance(agent, TrueKeyAgent) and env is not None:
        env = env.unwrapped
    return [_episode_and_ceiling(env, agent, seed, kb, ceiling) for seed, kb in scenes]


def _episode_and_ceiling(env, agent, seed: int, keyboard: str, ceiling: bool) -> tuple[dict, dict | None]:
    row = run_episode(env, agent, seed, explore=False, keyboard=keyboard)
    if not ceiling:
        return row, None
    raw = env.unwrapped
    return row, run_episode(raw, TrueKeyAgent(raw), seed, explore=False, keyboard=keyboard, reuse_start=True)


def _summary(scenes, rows: list[dict], keyboards, episodes: bool) -> dict:
    errs = [r["mean_error_mm"] for r in rows if r["mean_error_mm"] is not None]
    per = {kb: float(np.mean([r["success"] for r in rows if r["keyboard"] == kb])) for kb in keyboards}
    out = {"success_rate": float(np.mean([r["success"] for r in rows])),
           "mean_error_mm": float(np.mean(errs)) if errs else None, "per_keyboard": per}
    return {**out, "episodes": [{"seed": s, **r} for (s, _), r in zip(scenes, rows)]} if episodes else out


_WORKER: dict[str, tuple] = {}         # per worker process: its environment and agent, per config


def _greedy_episode(cfg: dict, weights: dict, seed: int, keyboard: str,
                    ceiling: bool = False) -> tuple[dict, dict | None]:
    """One held-out episode in a worker (evaluate's pool), and with `ceiling` the true-key policy's on the
    same scene after it: the environment and agent are built once per process and config; the policy's
    weights are the ones being evaluated."""
    key = json.dumps(cfg, sort_keys=True)
    if key not in _WORKER:
        torch.set_num_threads(1)
        _WORKER.clear()             # one configuration at a time: an environment holds PyBullet worlds
        _WORKER[key] = (make_env(cfg), make_agent(cfg, 0))
    env, agent = _WORKER[key]
    if weights is None:         # the true-key policy: the scenes' ceiling
        return _episode_and_ceiling(env.unwrapped, TrueKeyAgent(env), seed, keyboard, ceiling)
    agent.policy_module().load_state_dict(weights)
    return _episode_and_ceiling(env, agent, seed, keyboard, ceiling)


def describe_test(test: dict) -> str:
    """A run's test figure in words: "81.2% (ceiling 95.5%, where reachable 84.1%)"."""
    if "ceiling" not in test:           # (runs before the trainer ran the ceiling)
        return f"{test['success_rate']:.1%}"
    reach = test["success_where_reachable"]
    return (f"{test['success_rate']:.1%} (ceiling {test['ceiling']:.1%}, where reachable "
            f"{'-' if reach is None else f'{reach:.1%}'})")


def reachable_episodes(policy: dict, ceiling: dict) -> list[dict]:
    """The policy's episode rows (`evaluate(..., episodes=True)`) on the scenes the true-key policy's
    evaluation of the same scenes completes."""
    reached = {(e["seed"], e["keyboard"]): e["success"] for e in ceiling["episodes"]}
    if {(e["seed"], e["keyboard"]) for e in policy["episodes"]} != set(reached):
        raise ValueError("the policy's and the ceiling's episodes are not of the same scenes")
    return [e for e in policy["episodes"] if reached[(e["seed"], e["keyboard"])]]


def against_ceiling(policy: dict, ceiling: dict) -> dict:
    """A policy's evaluation against the true-key policy's on the same scenes: the ceiling (the share
    of scenes the true-key policy completes) and the policy's success where reachable (on those
    scenes alone; None where there are none)."""
    feasible = [e["success"] for e in reachable_episodes(policy, ceiling)]
    return {"ceiling": ceiling["success_rate"],
            "success_where_reachable": float(np.mean(feasible)) if feasible else None}


@dataclass
class TrainResult:
    algo: str
    episodes: int
    seconds: float
    best: dict = field(default_factory=dict)          # the best evaluation: episode, success_rate, ...
    episodes_to_goal: int | None = None               # first evaluation at >= 96%
    evaluations: list[dict] = field(default_factory=list)
    test: dict = field(default_factory=dict)          # the shipped policy on the test scenes (none: not run)


def is_demonstration(episode: int, fraction: float) -> bool:
    """Whether training episode `episode` (from 1) is a demonstration: `fraction` of them, evenly
    spread (0.25: episodes 4, 8, 12, ...)."""
    return fraction > 0 and math.floor(episode * fraction) > math.floor((episode - 1) * fraction)


def _paths(out: Path) -> dict[str, Path]:
    return {"log": out.with_suffix(".csv"), "eval": out.with_suffix(".eval.csv"), "fit": out.with_suffix(".fit.csv"),
            "test": out.with_suffix(".test.csv"), "ckpt": out.with_suffix(".ckpt")}


def _fmt(v):
    return "" if v is None else (f"{v:.4f}" if isinstance(v, float) else v)


def train(algo: str, episodes: int, seed: int, out: Path, resume: bool = False, config_file: Path | None = None,
          command: str = "", on_episode: Callable[[dict], None] | None = None,
          keyboards=BUILTIN_NAMES, eval_pool=None, on_test_start: Callable[[int], None] | None = None
          ) -> TrainResult:
    """`eval_pool`: where the held-out evaluations' episodes run (see `evaluate`); None: here.
    `on_test_start(scenes)` is told before the final test starts (it can outlast a short run's training)."""
    cfg = load_config(algo, config_file)
    torch.set_num_threads(1)
    paths = _paths(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    agent = make_agent(cfg, seed)
    discrete = cfg["agent"] == "dql"
    asymmetric = bool(cfg.get("asymmetric_critic"))
    critic_key = cfg.get("critic_truth", "critic_state")    # teacher_state: the true fingertips
    # The controller's state (arms pressed, steps used) rides in the replay's extra slot.
    controller_state = getattr(agent, "uses_controller_state", False)
    distill = cfg["agent"] == "distill"
    buffer = None if distill else ReplayBuffer(cfg["replay_size"], () if discrete else (6,), cfg["gamma"], cfg["n_step"],
                                               np.int64 if discrete else np.float32,
                                               extra_dim=6 if asymmetric else (CONTROLLER_STATE_SIZE if controller_state else 0),
                                               obs_shape=observation_shape(cfg["observation"]))
    env = make_env(cfg, keyboards)
    # Demonstrations (Vecerik et al. 2017's DDPGfD idea, off by default: the paper has none): a teacher
    # that reads the simulator's true keys drives some training episodes, and their transitions go into
    # the replay like any other. Training labels only: the policy still sees the camera alone.
    demo_fraction = float(cfg.get("demo_fraction", 0.0))
    if demo_fraction and discrete:
        raise ValueError("demo_fraction: demonstrations are for the continuous-action agents")
    teacher = TrueKeyPolicy(env) if demo_fraction else None
    log_fields = (*LOG_FIELDS, "demo") if demo_fraction else LOG_FIELDS
    first, elapsed, steps_done = 1, 0.0, 0
    best_state, result = None, TrainResult(algo, 0, 0.0)
    if resume:
        state = torch.load(paths["ckpt"] / "state.pt", weights_only=True)
        if state["algo"] != algo or state["seed"] != seed:
            raise ValueError(f"checkpoint in {paths['ckpt']} is of {state['algo']} seed {state['seed']}, "
                             f"not {algo} seed {seed}")
        agent.load_state_dict(state["agent"])
        agent.rng.bit_generator.state = json.loads(state["rng"])
        if buffer is not None:
            buffer.load(paths["ckpt"] / "replay.npz")
        first, elapsed, steps_done = state["episode"] + 1, state["wall_s"], state["steps"]
        best_state = state.get("best_policy")
        result = TrainResult(algo, 0, 0.0, json.loads(state["best"]), state.get("episodes_to_goal"),
                             json.loads(state["evaluations"]))
        _truncate_csv(paths["log"], state["episode"])
        _truncate_csv(paths["eval"], state["episode"])
        _truncate_csv(paths["fit"], state["episode"])
    else:
        for p in (paths["log"], paths["eval"], paths["fit"], paths["test"]):
            p.unlink(missing_ok=True)
    started = time.perf_counter() - elapsed
    rng = np.random.default_rng(seed + 7)          # mini-batch sampling
    if resume and "sample_rng" in state:       # (checkpoints of the first runs lack them)
        rng.bit_generator.state = json.loads(state["sample_rng"])
        if hasattr(agent, "gen"):
            agent.gen.set_state(state["torch_gen"])

    def on_step(obs, action, reward, nxt, terminated, over, info, next_info):
        nonlocal steps_done
        extra = ((info[critic_key], next_info[critic_key]) if asymmetric else
                 (info["controller_state"], next_info["controller_state"]) if controller_state else ())
        # With the steps used in the state the time limit is part of the task, so its end is a terminal
        # (Pardo et al. 2018); without, truncation bootstraps, as the paper's agents do.
        final = terminated or (over and bool(cfg.get("time_state")))
        if cfg.get("progress_reward"):
            reward += progress_reward(info["teacher_state"], next_info["teacher_state"], cfg["progress_reward"])
        reward = reward * cfg["reward_scale"]
        if cfg.get("reward_clip") is not None:
            reward = min(reward, cfg["reward_clip"])
        buffer.add(obs, action, reward, nxt, final, over, *extra)
        steps_done += 1
        if steps_done >= cfg["warmup_steps"] and len(buffer) >= cfg["batch_size"]:
            for _ in range(cfg["updates_per_step"]):
                agent.update(buffer.sample(cfg["batch_size"], rng))

    eval_env = None

    def evaluation_env():       # built at the first evaluation; with a pool its workers hold their own
        nonlocal eval_env
        eval_env = eval_env or (make_env(cfg) if eval_pool is None else None)
        return eval_env

    for ep in range(first, episodes + 1):
        demo = is_demonstration(ep, demo_fraction)
        row = run_episode(env, agent, seed * 1_000_000 + ep, explore=True, on_step=None if distill else on_step,
                          teacher=teacher if demo else None)
        if distill:
            steps_done += row["steps"]
        row = {"episode": ep, "seed": seed * 1_000_000 + ep, **row, "noise": agent.noise,
               "wall_s": time.perf_counter() - started, "demo": demo}
        agent.end_episode()
        if distill and ep % cfg["episodes_per_iteration"] == 0:
            fit = agent.end_iteration()
            _append_csv(paths["fit"], ("episode", "iteration", "loss", "states", "updates", "wall_s"),
                        {"episode": ep, "iteration": agent.iteration, **fit, "wall_s": time.perf_counter() - started})
        _append_csv(paths["log"], log_fields, row)
        if ep % cfg["eval_every"] == 0 or ep == episodes:
            ev = {"episode": ep, **evaluate(evaluation_env(), agent, cfg["eval_per_keyboard"], pool=eval_pool, cfg=cfg),
                  "wall_s": time.perf_counter() - started}
            result.evaluations.append(ev)
            _append_csv(paths["eval"], ("episode", "success_rate", "mean_error_mm", "wall_s", *BUILTIN_NAMES),
                        {**{k: ev[k] for k in ("episode", "success_rate", "mean_error_mm", "wall_s")},
                         **ev["per_keyboard"]})
            if _better(ev, result.best):
                result.best = ev
                best_state = {k: v.detach().clone() for k, v in agent.policy_module().state_dict().items()}
            if result.episodes_to_goal is None and ev["success_rate"] >= GOAL_SUCCESS:
                result.episodes_to_goal = ep
            row = {**row, "eval": ev}
        if ep % cfg["checkpoint_every"] == 0 or ep == episodes:
            _checkpoint(paths["ckpt"], algo, seed, ep, agent, buffer, time.perf_counter() - started, steps_done,
                        best_state, result, rng)
        if on_episode:
            on_episode(row)
    env.close()
    result.episodes, result.seconds = episodes, time.perf_counter() - started
    policy = agent.policy_module()
    if best_state is not None:
        policy.load_state_dict(best_state)
    if cfg.get("test_per_keyboard"):
        if on_test_start:
            on_test_start(cfg["test_per_keyboard"] * len(BUILTIN_NAMES))
        test_started = time.perf_counter()
        ceiling = {}
        if cfg.get("test_ceiling", True):     # (with a pool, each worker's true-key agent reads its own env)
            on_test, truth = evaluate_with_ceiling(evaluation_env(), agent, cfg["test_per_keyboard"],
                                                   pool=eval_pool, cfg=cfg, seed_base=TEST_SEED_BASE)
            ceiling = against_ceiling(on_test, truth)
        else:
            on_test = evaluate(evaluation_env(), agent, cfg["test_per_keyboard"], pool=eval_pool, cfg=cfg,
                               seed_base=TEST_SEED_BASE, episodes=True)
        on_test.pop("episodes")
        result.test = {"episode": result.best.get("episode"), "seed_base": TEST_SEED_BASE, **on_test, **ceiling,
                       "scenes": cfg["test_per_keyboard"] * len(BUILTIN_NAMES),
                       "wall_s": time.perf_counter() - test_started}
        paths["test"].unlink(missing_ok=True)     # one row: the policy this run ships
        _append_csv(paths["test"], ("episode", "seed_base", "scenes", "success_rate", "mean_error_mm", "ceiling",
                                    "success_where_reachable", "wall_s", *BUILTIN_NAMES),
                    {**result.test, **result.test["per_keyboard"]})
    if eval_env is not None:
        eval_env.close()
    meta = {"command": command, "algo": algo, "seed": seed, "episodes": episodes,
            "train_seconds": round(result.seconds, 1), "env_steps": steps_done, "torch_threads": 1,
            "best": json.dumps(result.best), "episodes_to_96": result.episodes_to_goal,
            "test": json.dumps(result.test), "config": json.dumps(cfg)}
    # An offset student's outputs are turned into actions as in training (distill.offset_action).
    offset = {k: cfg[k] for k in OFFSET_SETTINGS} if cfg.get("offset_range_mm") else {}
    save_model(out, POLICY_KIND, {"agent": cfg["agent"], "observation": cfg["observation"], "start": cfg["start"],
                                  "max_steps": cfg["max_steps"], **({"full_press": True} if distill or cfg.get("full_press") else {}),
                                  **offset, **policy.config}, policy, meta)
    return result


def _better(ev: dict, best: dict) -> bool:
    if not best:
        return True
    if ev["success_rate"] != best["success_rate"]:
        return ev["success_rate"] > best["success_rate"]
    return (ev["mean_error_mm"] or 1e9) < (best["mean_error_mm"] or 1e9)


def _checkpoint(folder: Path, algo, seed, episode, agent, buffer, wall_s, steps, best_state, result, rng) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    if buffer is not None:
        buffer.save(folder / "replay.tmp.npz")
    torch.save({"algo": algo, "seed": seed, "episode": episode, "agent": agent.state_dict(),
                "rng": json.dumps(agent.rng.bit_generator.state), "wall_s": wall_s, "steps": steps,
                "best_policy": best_state, "best": json.dumps(result.best),
                "episodes_to_goal": result.episodes_to_goal, "evaluations": json.dumps(result.evaluations),
                "sample_rng": json.dumps(rng.bit_generator.state),
                **({"torch_gen": agent.gen.get_state()} if hasattr(agent, "gen") else {})},
               folder / "state.tmp.pt")
    # Both files replace the old ones only once both are written: a kill mid-save leaves a usable pair.
    if buffer is not None:
        (folder / "replay.tmp.npz").replace(folder / "replay.npz")
    (folder / "state.tmp.pt").replace(folder / "state.pt")


def _append_csv(path: Path, fields, row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields), extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow({k: _fmt(row.get(k)) for k in fields})


def _truncate_csv(path: Path, last_episode: int) -> None:
    """Drop rows after the checkpoint (a run killed between checkpoints logged episodes it will redo)."""
    if not path.exists():
        return
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
        fields = rows[0].keys() if rows else None
    if fields is None:
        return
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        w.writerows(r for r in rows if int(r["episode"]) <= last_episode)


def read_log(path: Path) -> list[dict]:
    with Path(path).open(newline="") as f:
        return list(csv.DictReader(f))
