"""The robot as typist knows it: the project's URDF plus `robots/<name>/robot.yaml` (chains, finger,
camera, limits, postures). Both drivers and the IK read the robot from here, so there is one source."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
ARMS = ("left", "right")


@dataclass(frozen=True)
class ArmSpec:
    joints: tuple[str, ...]
    end_frame: str
    tip_frame: str
    press_joint: str
    press_tip_frame: str


@dataclass(frozen=True)
class MarkerSpec:
    """A calibration ball on the back of a hand: its centre's frame, its radius and its colour."""
    frame: str
    radius: float
    rgb: tuple[float, float, float]


@dataclass(frozen=True)
class CameraSpec:
    frame: str
    width: int
    height: int
    hfov_deg: float
    near: float
    far: float
    cx: float                   # principal point (px, pixel centres at integer coordinates)
    cy: float

    @property
    def fx(self) -> float:
        """Focal length in pixels (square pixels, principal point at the image centre)."""
        return (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2 * math.atan((self.height / 2) / self.fx))

    def intrinsics(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fx, self.cy], [0, 0, 1.0]])


@dataclass(frozen=True)
class RobotModel:
    urdf: Path
    base_height: float
    arms: dict[str, ArmSpec]
    torso_joint: str
    head_joints: tuple[str, ...]
    camera: CameraSpec
    press_stroke: float
    press_speed: float
    press_force: float
    tip_rgb: tuple[float, float, float]     # the fingertip's colour, for the camera
    velocity_limit: float
    acceleration_limit: float
    workspace_min: np.ndarray
    workspace_max: np.ndarray
    posture: dict[str, float]
    home_tips: dict[str, np.ndarray]
    head_pose: dict[str, float]
    table_z: float              # the table top in the base frame as measured at setup (the robot's belief)
    markers: dict[str, MarkerSpec]
    camera_calibration_tips: tuple[tuple[float, float, float], ...]   # left tip x, y, height over the table

    @property
    def arm_joints(self) -> tuple[str, ...]:
        """Every joint the IK moves: torso first, then left and right arm chains."""
        return (self.torso_joint,) + self.arms["left"].joints + self.arms["right"].joints


def load_robot(name: str = "thormang3") -> RobotModel:
    folder = ROBOTS_DIR / name
    cfg = yaml.safe_load((folder / "robot.yaml").read_text())
    arms = {side: ArmSpec(tuple(a["joints"]), a["end_frame"], a["tip_frame"], a["press_joint"], a["press_tip_frame"])
            for side, a in cfg["arms"].items()}
    cam = cfg["camera"]
    posture = dict(cfg["posture_left"])
    # The right arm mirrors the left: q_right = -q_left joint by joint.
    for lj, rj in zip(arms["left"].joints, arms["right"].joints):
        posture[rj] = -posture[lj]
    posture[cfg["torso_joint"]] = 0.0
    return RobotModel(
        urdf=folder / cfg["urdf"],
        base_height=float(cfg["base_height_m"]),
        arms=arms,
        torso_joint=cfg["torso_joint"],
        head_joints=tuple(cfg["head_joints"]),
        camera=CameraSpec(cam["frame"], int(cam["width"]), int(cam["height"]), float(cam["hfov_deg"]),
                          float(cam["near_m"]), float(cam["far_m"]),
                          *map(float, cam.get("principal_point_px", (cam["width"] / 2, cam["height"] / 2)))),
        press_stroke=float(cfg["finger"]["press_stroke_m"]),
        press_speed=float(cfg["finger"]["press_speed_m_s"]),
        press_force=float(cfg["finger"]["press_force_n"]),
        tip_rgb=tuple(float(v) for v in cfg["finger"]["tip_rgb"]),
        velocity_limit=float(cfg["limits"]["velocity_rad_s"]),
        acceleration_limit=float(cfg["limits"]["acceleration_rad_s2"]),
        workspace_min=np.array(cfg["limits"]["workspace_min"], float),
        workspace_max=np.array(cfg["limits"]["workspace_max"], float),
        posture=posture,
        home_tips={k: np.array(v, float) for k, v in cfg["home_tips"].items()},
        head_pose=dict(cfg["head_pose"]),
        table_z=float(cfg["setup"]["table_z_m"]),
        markers={arm: MarkerSpec(cfg["markers"][arm]["frame"], float(cfg["markers"]["radius_m"]),
                                 tuple(float(v) for v in cfg["markers"][arm]["rgb"])) for arm in ARMS},
        camera_calibration_tips=tuple(tuple(float(v) for v in row) for row in cfg["camera_calibration_tips"]),
    )
