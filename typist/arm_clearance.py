"""How far apart the two arms are: the smallest distance between the collision shapes of one arm
(forearm, hand, stylus, fingertip) and those of the other, on the robot's own model (its URDF's
shapes, hpp-fcl through placo). It is what lets typing bring the hands close together where their
forearms stay apart, instead of keeping them one fixed, worst-case distance apart everywhere.
"""
from __future__ import annotations

import numpy as np
import placo

from .robot_model import RobotModel


class ArmClearance:
    """Distances between the left arm's shapes and the right arm's, for joint positions."""

    def __init__(self, model: RobotModel):
        self.model = model
        self.robot = placo.RobotWrapper(str(model.urdf))
        side = [g.name[:2] for g in self.robot.collision_model.geometryObjects]
        self._sides = side
        if not ({"l_", "r_"} <= set(side)):
            raise ValueError(f"{model.urdf} has no collision shapes on both arms")

    def _set(self, q: dict[str, float]) -> None:
        for name, value in q.items():
            self.robot.set_joint(name, float(value))

    def _now(self) -> float:
        self.robot.update_kinematics()
        s = self._sides
        return min(d.min_distance for d in self.robot.distances() if {s[d.objA], s[d.objB]} == {"l_", "r_"})

    def distance(self, q: dict[str, float]) -> float:
        """The smallest left-to-right distance (m; negative: the shapes overlap) at joint positions `q`
        (joints not in `q` as last set)."""
        self._set(q)
        return self._now()

    def between(self, base: dict[str, float], mine: list[dict[str, float]],
                theirs: list[dict[str, float]]) -> np.ndarray:
        """The distance for every pairing of a pose of one arm (`mine`, its joints) with a pose of the
        other (`theirs`), the rest of the robot (the torso) at `base`: [i, j]."""
        self._set(base)
        out = np.empty((len(mine), len(theirs)))
        for j, qj in enumerate(theirs):
            self._set(qj)
            for i, qi in enumerate(mine):
                self._set(qi)
                out[i, j] = self._now()
        return out
