"""Camera self-calibration: the robot measures how its head camera is really mounted, with its own hands.

No camera is mounted exactly as drawn: a centimetre and a degree off move every vision estimate on the
table by about half a key. So the robot shows the calibration balls on the backs of its hands to the
head camera at a spread of poses (robot.yaml, `camera_calibration_tips`: both arms, three heights),
finds each ball in the frame (perception.markers) and pairs it with where forward kinematics of the
encoders puts the ball's centre. The torso turns the head with it, so each centre is taken into the
camera's nominal frame at that moment (which moves with the head); the camera mounting that best
reprojects those points onto their sightings (`cv2.solvePnPRansac` seeded with the nominal mounting,
then Levenberg-Marquardt on the inliers) is the camera as the arms see it, so vision and arm agree
where it matters: on the table, in the arms' own frame (joint zero errors included, as far as they
are consistent).

The result is the camera's optical frame in the nominal one (`correction`), kept in a calibration file
per robot setup (`setup_path`): the real robot's survives restarts; a simulated scene's is its own.
A calibration is reused while it is valid (same setup, same head pose, good quality).
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from .drivers.base import Driver
from .kinematics import IKError
from .motion import go_home, move_tips_and_wait
from .perception.frames import project
from .perception.markers import find_marker, hue_of
from .robot_model import ARMS

FORMAT = 1
MIN_POINTS = 12              # sightings needed for a calibration (each pose gives up to two)
MAX_RMS_PX = 1.5             # the fit's reprojection error: above this the sightings or the model are bad
RANSAC_PX = 3.0
MAX_CORRECTION_M = 0.05      # a camera further than this from its drawing is not mis-mounted, it is elsewhere
MAX_CORRECTION_DEG = 5.0
HEAD_TOLERANCE_RAD = 1e-3    # the head must look where it looked during calibration


class CameraCalibrationError(RuntimeError):
    """The camera could not be calibrated (too few markers seen, a poor fit)."""


@dataclass
class CameraCalibration:
    correction: list[list[float]]   # 4x4: the camera's optical frame in the nominal one
    rms_px: float                   # reprojection error of the inliers
    max_px: float
    points: int                     # sightings used (inliers)
    sightings: int                  # markers found
    poses: int                      # poses shown
    head: dict[str, float]          # head joint positions it holds for
    setup: str                      # which robot setup it belongs to
    sim_seconds: float              # the robot's time it took
    created: str = ""
    format: int = FORMAT

    @property
    def matrix(self) -> np.ndarray:
        return np.array(self.correction, float)

    @property
    def offset_mm(self) -> float:
        """How far the measured camera is from where it is drawn."""
        return float(np.linalg.norm(self.matrix[:3, 3]) * 1000)

    @property
    def rotation_deg(self) -> float:
        return rotation_angle_deg(self.matrix[:3, :3])

    def quality(self) -> dict:
        return {"rms_px": round(self.rms_px, 3), "max_px": round(self.max_px, 3), "points": self.points,
                "sightings": self.sightings, "poses": self.poses, "offset_mm": round(self.offset_mm, 2),
                "rotation_deg": round(self.rotation_deg, 3), "sim_seconds": round(self.sim_seconds, 2)}

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(asdict(self), indent=1) + "\n")
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> "CameraCalibration | None":
        """The calibration in `path`, or None if there is none or it is unreadable / of another format."""
        try:
            data = json.loads(path.read_text())
            if data.get("format") != FORMAT:
                return None
            cal = cls(**data)
            if cal.matrix.shape != (4, 4) or not np.isfinite(cal.matrix).all():
                return None
            return cal
        except (OSError, ValueError, TypeError):
            return None


def rotation_angle_deg(rot: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip((np.trace(rot) - 1) / 2, -1.0, 1.0))))


def setup_path(setup: str) -> Path:
    """Where a robot setup's calibration lives: $TYPIST_HOME/calibration/SETUP.json (~/.typist)."""
    home = Path(os.environ.get("TYPIST_HOME", Path.home() / ".typist"))
    return home / "calibration" / f"{setup}.json"


def valid_for(cal: CameraCalibration | None, driver: Driver) -> bool:
    """Whether `cal` can be used on this driver now: its setup, its head pose, its quality."""
    if cal is None or cal.setup != driver.setup_id:
        return False
    q = driver.joint_positions()
    if any(abs(q.get(name, math.inf) - value) > HEAD_TOLERANCE_RAD for name, value in cal.head.items()):
        return False
    return (cal.points >= MIN_POINTS and cal.rms_px <= MAX_RMS_PX and cal.offset_mm <= MAX_CORRECTION_M * 1000
            and cal.rotation_deg <= MAX_CORRECTION_DEG)


def calibration_tips(driver: Driver) -> list[dict[str, np.ndarray]]:
    """The fingertip targets of the calibration poses (robot.yaml), at heights over the table as set up."""
    rows = driver.model.camera_calibration_tips
    out = []
    for i, (x, y, h) in enumerate(rows):
        rx, ry, rh = rows[(i + 1) % len(rows)]
        out.append({"left": np.array([x, y, driver.model.table_z + h]),
                    "right": np.array([rx, -ry, driver.model.table_z + rh])})
    return out


def sight_markers(driver: Driver, camera_pose: np.ndarray | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per arm whose ball is wholly in view: (its centre by FK in the frame of `camera_pose`, by default
    the nominal camera; its centroid in the image, px)."""
    frame = driver.camera_frame()
    k = driver.model.camera.intrinsics()
    camera_pose = driver.nominal_camera_pose() if camera_pose is None else camera_pose
    cam_inv = np.linalg.inv(camera_pose)
    out = {}
    for arm, centre in driver.marker_positions().items():
        spec = driver.model.markers[arm]
        local = cam_inv[:3, :3] @ centre + cam_inv[:3, 3]
        if local[2] <= 0:
            continue
        expected = project(local, np.eye(4), k)[0]
        seen = find_marker(frame, hue_of(spec.rgb), expected, k[0, 0] * spec.radius / local[2])
        if seen is not None:
            out[arm] = (local, seen.uv)
    return out


def _pose_from_pnp(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    """solvePnP's camera-from-object transform -> the camera's pose in the object points' frame."""
    rot, _ = cv2.Rodrigues(rvec)
    cam_T_obj = np.eye(4)
    cam_T_obj[:3, :3], cam_T_obj[:3, 3] = rot, np.ravel(tvec)
    return np.linalg.inv(cam_T_obj)


def solve_camera_pose(points: np.ndarray, pixels: np.ndarray, k: np.ndarray, guess: np.ndarray = np.eye(4)
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The camera pose (in the frame of `points`) reprojecting `points` onto `pixels`, starting from
    `guess`; returns it and the inlier mask."""
    inv = np.linalg.inv(guess)
    rvec0, _ = cv2.Rodrigues(inv[:3, :3])
    tvec0 = inv[:3, 3].reshape(3, 1).copy()
    obj = points.astype(np.float64).reshape(-1, 1, 3)
    img = pixels.astype(np.float64).reshape(-1, 1, 2)
    ok, rvec, tvec, inliers = cv2.solvePnPRansac(obj, img, k, None, rvec0.copy(), tvec0, useExtrinsicGuess=True,
                                                 iterationsCount=200, reprojectionError=RANSAC_PX,
                                                 flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok or inliers is None or len(inliers) < 6:
        raise CameraCalibrationError("the marker sightings fit no camera pose")
    mask = np.zeros(len(points), bool)
    mask[inliers.ravel()] = True
    rvec, tvec = cv2.solvePnPRefineLM(obj[mask], img[mask], k, None, rvec, tvec)
    return _pose_from_pnp(rvec, tvec), mask


def self_calibrate(driver: Driver, progress=None, move=move_tips_and_wait) -> CameraCalibration:
    """Show the markers at every calibration pose, fit the camera's mounting, go home. Raises
    CameraCalibrationError when the result would not be trustworthy. `progress(done, total)`;
    `move(driver, tips)` takes the fingertips to a pose (the learning environment jumps there)."""
    start = driver.time()
    k = driver.model.camera.intrinsics()
    go_home(driver)
    points, pixels, poses = [], [], 0          # marker centres in the nominal camera frame; sightings
    targets = calibration_tips(driver)
    for i, tips in enumerate(targets):
        try:
            move(driver, tips)
        except IKError:
            continue                            # out of reach on this robot: the others suffice
        poses += 1
        for centre, uv in sight_markers(driver).values():
            points.append(centre)
            pixels.append(uv)
        if progress:
            progress(i + 1, len(targets))
    go_home(driver)
    if len(points) < MIN_POINTS:
        raise CameraCalibrationError(f"saw the hand markers only {len(points)} times in {poses} poses "
                                     f"(need {MIN_POINTS}): are they on the hands and in the camera's view?")
    points, pixels = np.array(points), np.array(pixels)
    correction, inliers = solve_camera_pose(points, pixels, k)
    residual = np.linalg.norm(project(points[inliers], correction, k) - pixels[inliers], axis=1)
    q = driver.joint_positions()
    cal = CameraCalibration(
        correction=correction.tolist(), rms_px=float(np.sqrt(np.mean(residual ** 2))),
        max_px=float(residual.max()), points=int(inliers.sum()), sightings=len(points), poses=poses,
        head={name: float(q[name]) for name in driver.model.head_joints}, setup=driver.setup_id,
        sim_seconds=driver.time() - start, created=time.strftime("%Y-%m-%dT%H:%M:%S"))
    if cal.points < MIN_POINTS:
        raise CameraCalibrationError(f"only {cal.points} of {len(points)} marker sightings agree on a camera pose "
                                     f"(need {MIN_POINTS})")
    if cal.rms_px > MAX_RMS_PX:
        raise CameraCalibrationError(f"the camera fit is off by {cal.rms_px:.2f} px RMS (at most {MAX_RMS_PX})")
    if cal.offset_mm > MAX_CORRECTION_M * 1000 or cal.rotation_deg > MAX_CORRECTION_DEG:
        raise CameraCalibrationError(f"the camera seems {cal.offset_mm:.0f} mm and {cal.rotation_deg:.1f} deg from "
                                     "where it is mounted: check the head and the markers")
    return cal


def apply(driver: Driver, cal: CameraCalibration) -> None:
    """From now on the driver's camera pose is the measured one."""
    driver.camera_correction = cal.matrix


def ensure_calibrated(driver: Driver, save: bool = True, progress=None, move=move_tips_and_wait
                      ) -> tuple[CameraCalibration, bool]:
    """Reuse the setup's valid calibration, or run the self-calibration (and keep it, with `save`);
    applies it to the driver. Returns (calibration, whether it was measured just now)."""
    path = setup_path(driver.setup_id)
    cal = CameraCalibration.load(path) if save else None
    fresh = not valid_for(cal, driver)
    if fresh:
        cal = self_calibrate(driver, progress, move)
        if save:
            cal.save(path)
    apply(driver, cal)
    return cal, fresh
