"""Every key of every built-in keyboard is reachable, finger down, without the arms crossing, over the
default range of keyboard poses (the corners of the position jitter and yaw range)."""
import itertools
import math

import numpy as np
import pytest
from arm_clearance import ArmClearance

from typist.drivers.sim import SceneConfig, ScenePose, keyboard_to_base, sample_pose
from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, reference_keys
from typist.kinematics import DualArmIK
from typist.motion import HOVER_M
from typist.robot_model import load_robot
from typist.typewriter import MIN_HAND_GAP_MM, arm_for

MODEL = load_robot()
CFG = SceneConfig()


CLEARANCE = ArmClearance()


def corner_poses(kb):
    """The scene sampler's extremes: x and y jitter and yaw at both ends of their ranges."""
    a, l = reference_keys(kb)
    mid = (np.array(a.center) + np.array(l.center)) / 2
    for dx, dy, yaw in itertools.product((-1, 1), (-1, 1), (-1, 1)):
        yaw_r = math.radians(yaw * CFG.yaw_range_deg)
        target = np.array([CFG.home_row_x + dx * CFG.jitter_x, dy * CFG.jitter_y])
        centre = target - keyboard_to_base(ScenePose(0, 0, yaw_r), mid)[0]
        yield ScenePose(float(centre[0]), float(centre[1]), yaw_r)


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_every_key_reachable_without_crossing(name):
    kb = builtin_keyboard(name)
    ik = DualArmIK(MODEL)
    top = CFG.table_z + kb.height_mm / 1000
    a, l = reference_keys(kb)
    for pose in corner_poses(kb):
        q = ik.home().q
        rest = {"left": a, "right": l}
        for key in sorted(kb.keys, key=lambda k: k.center[0]):
            arm = arm_for(kb, key)
            idle = "right" if arm == "left" else "left"
            # The idle arm rests on its reference key, moved outwards if the hands would be too close.
            rest_x = rest[idle].center[0]
            sign = 1 if idle == "right" else -1
            rest_x = rest_x if sign * (rest_x - key.center[0]) >= MIN_HAND_GAP_MM else key.center[0] + sign * MIN_HAND_GAP_MM
            pts = keyboard_to_base(pose, np.array([key.center, [rest_x, rest[idle].center[1]]]))
            targets = {arm: np.array([*pts[0], top + HOVER_M]), idle: np.array([*pts[1], top + HOVER_M])}
            sol = ik.solve(targets, q)
            assert sol.position_error[arm] < 2e-4 and sol.axis_error[arm] < 5e-3, (name, pose, key.name)
            assert sol.position_error[idle] < 2e-4, (name, pose, key.name, "idle arm")
            # No crossing: along the keyboard's rows the left hand stays left of the right hand,
            # at the fingertip and at the wrist, and the arms' collision shapes stay apart.
            across = np.array([math.sin(pose.yaw), -math.cos(pose.yaw)])   # keyboard +x in base xy
            for frame in ("tip_rest_link", "arm_wr_p_link"):
                lp = ik.frame_position(sol.q, f"l_{frame}")
                rp = ik.frame_position(sol.q, f"r_{frame}")
                assert (rp[:2] - lp[:2]) @ across > 0.0, (name, pose, key.name, frame)
            assert CLEARANCE.distance(sol.q) > 0.005, (name, pose, key.name, "arms touch")
            q = sol.q


def test_sampled_poses_stay_inside_the_corner_range():
    kb = builtin_keyboard("A")
    a, l = reference_keys(kb)
    mid = (np.array(a.center) + np.array(l.center)) / 2
    for seed in range(50):
        pose = sample_pose(kb, seed)
        assert abs(math.degrees(pose.yaw)) <= CFG.yaw_range_deg
        m = keyboard_to_base(pose, mid)[0]
        assert abs(m[0] - CFG.home_row_x) <= CFG.jitter_x and abs(m[1]) <= CFG.jitter_y


def test_an_unreachable_goal_names_the_arm_that_fails(monkeypatch):
    """IKError names the arm whose goal failed, by position or else by the finger's axis (it named the
    arm with the larger position error, which on an axis-only failure was the other arm, "off by 0.0 mm")."""
    from typist.kinematics import IKError, IKSolution
    ik = DualArmIK(MODEL)
    q0, goal = ik.home().q, {"left": np.array([0.4, 0.2, 0.0])}
    monkeypatch.setattr(ik, "solve", lambda *a, **k: IKSolution({}, {"left": 1e-5, "right": 1e-4},
                                                                  {"left": 0.3, "right": 0.0}))
    with pytest.raises(IKError, match=r"the left arm reaches .* only with the finger about 17 deg off"):
        ik.solve_or_raise(goal, q0)
    monkeypatch.setattr(ik, "solve", lambda *a, **k: IKSolution({}, {"left": 1e-5, "right": 0.01},
                                                                  {"left": 0.0, "right": 0.0}))
    with pytest.raises(IKError, match=r"the right arm cannot reach .* \(off by 10.0 mm\)"):
        ik.solve_or_raise(goal, q0)
