"""Dual-arm inverse kinematics with placo on the project's URDF.

Both fingertips are solved at once because they share the torso yaw, which is what lets the arms
reach the keys in the middle of a keyboard (without it each hand, pointing down, barely reaches the
robot's midline: shared/reference/thormang3/REACH_GRIDS.txt). Each finger must point straight down;
its rotation about the vertical is left free, which widens the reach a lot. A weak posture task keeps
the elbows down and the solution continuous from one key to the next.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import placo

from .robot_model import ARMS, RobotModel

DOWN = np.array([0.0, 0.0, -1.0])
POSITION_TOL = 2e-4      # m
AXIS_TOL = 5e-3          # rad (the axis-align task's error is about the angle for small errors)
NEAR_M = 5e-3            # m: a start this close to converging is iterated further before the next


class IKError(RuntimeError):
    """A fingertip target the arms cannot reach with the finger pointing down."""


@dataclass
class IKSolution:
    q: dict[str, float]             # every joint the IK owns (torso + both arms)
    position_error: dict[str, float]  # m, per arm solved
    axis_error: dict[str, float]


class DualArmIK:
    """Fingertip targets in the base frame (pelvis) -> joint positions within the URDF limits."""

    def __init__(self, model: RobotModel):
        self.model = model
        self.robot = placo.RobotWrapper(str(model.urdf), placo.Flags.ignore_collisions)
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(True)       # placo always adds a floating base; the pelvis is fixed
        self.solver.enable_joint_limits(True)
        self.solver.enable_velocity_limits(False)
        for name in list(model.head_joints) + [a.press_joint for a in model.arms.values()]:
            self.solver.mask_dof(name)
        self.position = {}
        self.axis = {}
        for arm in ARMS:
            spec = model.arms[arm]
            self.position[arm] = self.solver.add_position_task(spec.tip_frame, np.zeros(3))
            self.position[arm].configure(f"{arm}_tip", "soft", 1.0)
            self.axis[arm] = self.solver.add_axisalign_task(spec.end_frame, np.array([1.0, 0, 0]), DOWN)
            self.axis[arm].configure(f"{arm}_down", "soft", 1.0)
        self.posture = self.solver.add_joints_task()
        self.posture.configure("posture", "soft", 1e-4)
        self.solver.add_regularization_task(1e-5)
        self._masked: set[str] = set()

    # -- forward kinematics ------------------------------------------------------------------
    def _set_state(self, q: dict[str, float]) -> None:
        for name, value in q.items():
            self.robot.set_joint(name, float(value))
        self.robot.update_kinematics()

    def frame_poses(self, q: dict[str, float], frames: list[str]) -> dict[str, np.ndarray]:
        """4x4 poses of `frames` in the base frame at joint positions `q` (joints not in `q` as last
        set), from one kinematics update."""
        self._set_state(q)
        return {f: np.array(self.robot.get_T_world_frame(f)) for f in frames}

    def frame_positions(self, q: dict[str, float], frames: list[str]) -> dict[str, np.ndarray]:
        return {f: pose[:3, 3] for f, pose in self.frame_poses(q, frames).items()}

    def frame_position(self, q: dict[str, float], frame: str) -> np.ndarray:
        return self.frame_positions(q, [frame])[frame]

    def tip_positions(self, q: dict[str, float]) -> dict[str, np.ndarray]:
        at = self.frame_positions(q, [self.model.arms[arm].tip_frame for arm in ARMS])
        return {arm: at[self.model.arms[arm].tip_frame] for arm in ARMS}

    # -- inverse kinematics ------------------------------------------------------------------
    def _mask(self, names: set[str]) -> None:
        for name in self._masked - names:
            self.solver.unmask_dof(name)
        for name in names - self._masked:
            self.solver.mask_dof(name)
        self._masked = set(names)

    def solve(self, targets: dict[str, np.ndarray], q_start: dict[str, float], lock_torso: bool = False,
              iterations: int = 40) -> IKSolution:
        """Joint positions putting each tip on its target, finger down, starting from `q_start`.

        An arm without a target holds its tip where it is (the torso turns both shoulders, so the
        other arm must compensate); `lock_torso` keeps the torso still (an arm holding a key down
        must not be swept off it). Tries the start pose with and without the torso, then the
        natural posture, and returns the first solution that converges (else the closest).
        """
        current = self.tip_positions(q_start)
        goals = {arm: np.asarray(targets.get(arm, current[arm]), float) for arm in ARMS}
        for arm in ARMS:
            self.position[arm].target_world = goals[arm]
        natural = {**q_start, **{k: v for k, v in self.model.posture.items() if k != self.model.torso_joint}}
        locks = (True,) if lock_torso else (False, True)
        best = None
        for start, locked in [(q, lock) for q in (q_start, natural) for lock in locks]:
            self._mask({self.model.torso_joint} if locked else set())
            self.robot.reset()
            self._set_state(start)
            sol = self._iterate(goals, iterations)
            if not self.converged(sol) and max(sol.position_error.values()) < NEAR_M:
                # Close but slow (an unusual start, e.g. a joint left where it stuck): keep going
                # from here rather than give up a reachable target by a fraction of a millimetre.
                sol = self._iterate(goals, 4 * iterations, posture=False)
            if self.converged(sol):
                return sol
            if best is None or max(sol.position_error.values()) < max(best.position_error.values()):
                best = sol
        return best

    def _iterate(self, targets, iterations, posture: bool = True) -> IKSolution:
        # First with the posture task, to choose a natural solution; then without it, since a soft
        # posture also pulls the tips off their targets by up to a millimetre.
        for posture_weight in ((1e-4, 0.0) if posture else (0.0,)):
            self.posture.configure("posture", "soft", posture_weight)
            for _ in range(iterations):
                self.solver.solve(True)
                self.robot.update_kinematics()
                errs = self._errors(targets)
                if all(p < POSITION_TOL * 0.2 and a < AXIS_TOL * 0.2 for p, a in errs.values()):
                    break
        errs = self._errors(targets)
        q = {name: float(self.robot.get_joint(name)) for name in self.model.arm_joints}
        return IKSolution(q, {a: e[0] for a, e in errs.items()}, {a: e[1] for a, e in errs.items()})

    def _errors(self, targets) -> dict[str, tuple[float, float]]:
        out = {}
        for arm in targets:
            self.position[arm].update()
            self.axis[arm].update()
            out[arm] = (float(self.position[arm].error_norm()), float(self.axis[arm].error_norm()))
        return out

    @staticmethod
    def converged(sol: IKSolution) -> bool:
        return all(e < POSITION_TOL for e in sol.position_error.values()) and all(
            e < AXIS_TOL for e in sol.axis_error.values())

    def solve_or_raise(self, targets, q_start, lock_torso=False) -> IKSolution:
        sol = self.solve(targets, q_start, lock_torso)
        if not self.converged(sol):
            # The arm that fails: by position if one does, else by the finger's axis (naming the arm
            # with the larger position error alone named the other arm, "off by 0.0 mm").
            failing = [a for a in ARMS if sol.position_error[a] >= POSITION_TOL] or \
                [a for a in ARMS if sol.axis_error[a] >= AXIS_TOL]
            worst = max(failing, key=lambda a: (sol.position_error[a], sol.axis_error[a]))
            goal = np.round(np.asarray(self.position[worst].target_world), 3).tolist()
            if sol.position_error[worst] >= POSITION_TOL:
                raise IKError(f"the {worst} arm cannot reach {goal} m with the finger down "
                              f"(off by {sol.position_error[worst] * 1000:.1f} mm)")
            raise IKError(f"the {worst} arm reaches {goal} m only with the finger about "
                          f"{np.degrees(sol.axis_error[worst]):.0f} deg off pointing down")
        return sol

    def home(self) -> IKSolution:
        """The home pose: both tips at their home points, torso straight."""
        start = dict(self.model.posture)
        return self.solve_or_raise(dict(self.model.home_tips), start, lock_torso=True)
