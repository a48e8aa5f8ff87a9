"""Training moves the arms kinematically; calibration moves them physically. How much does that cost?

    python benchmarks/motion_gap.py --policy fovea --keyboard D --episodes 30 [--randomize]

Three success rates for one trained policy and keyboard, `episodes` scenes each:
  env        the training environment's episodes (kinematic jumps between presses), seeds 7000 + i;
  physical   `calibrate` in the simulator, the arms driven through their controllers (the product's
             path, as on the real robot, without its camera self-calibration, closed-loop start or
             retries, so that only the policy acts), scene seeds 1000 + i;
  kinematic  the same calibrations with each move replaced by a kinematic jump (as in training).
"""
from __future__ import annotations

import argparse

import numpy as np

import typist.policies as policies
from typist.calibrate import calibrate
from typist.drivers import sim
from typist.keyboard import builtin_keyboard
from typist.learning.env import ReferenceKeysEnv
from typist.motion import plan_tips


def jump_tips(driver, targets, lock_torso=False):
    q = {**driver.joint_positions(), **plan_tips(driver, targets, lock_torso, spacing=0.03)[-1]}
    driver.jump_to({n: q[n] for n in driver.model.arm_joints})


def calibrations(kb, pol, n: int, randomize: bool) -> float:
    ok = []
    for s in range(n):
        driver, _ = sim.open_sim(kb, 1000 + s, 5.0, randomize=randomize)
        # The policy on its own, as in training: the camera as drawn, no closed-loop start, one attempt.
        ok.append(calibrate(driver, kb, pol, camera=False, closed_loop=False, retries=0).success)
        driver.close()
    return float(np.mean(ok))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--policy", default="fovea")
    ap.add_argument("--keyboard", default="D")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--randomize", action="store_true")
    args = ap.parse_args()
    kb = builtin_keyboard(args.keyboard)
    pol = policies.LearnedPolicy(args.policy)
    env = ReferenceKeysEnv([args.keyboard], observation=pol.observation, randomize=args.randomize, start="fit")
    ok = []
    for i in range(args.episodes):
        obs, info = env.reset(seed=7000 + i)
        over = False
        while not over:
            obs, _, terminated, truncated, info = env.step(pol.act(obs))
            over = terminated or truncated
        ok.append(info["success"])
    env.close()
    physical = calibrations(kb, pol, args.episodes, args.randomize)
    real_moves = policies.move_tips_and_wait
    policies.move_tips_and_wait = jump_tips
    try:
        kinematic = calibrations(kb, pol, args.episodes, args.randomize)
    finally:
        policies.move_tips_and_wait = real_moves
    looks = "randomised" if args.randomize else "plain"
    print(f"{args.policy} on {args.keyboard}, {looks} looks, {args.episodes} scenes each: "
          f"env {np.mean(ok):.1%}, calibrate physical {physical:.1%}, calibrate kinematic {kinematic:.1%}")


if __name__ == "__main__":
    main()
