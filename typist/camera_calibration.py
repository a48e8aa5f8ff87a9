"""Camera self-calibration: the robot measures how its head camera is really mounted, with its own hands.

No camera is mounted exactly as drawn: a centimetre and a degree off move every vision estimate on the
table by about half a key. So the robot shows the calibration balls on the backs of its hands to the
head camera at a spread of poses (robot.yaml, `camera_calibration_tips`: both arms, 60-180 mm over the
table), finds each ball in the frame (perception.markers) and pairs it with where forward kinematics of
the encoders puts the ball's centre. The torso turns the head with it, so each centre is taken into the
camera's nominal frame at that moment (which moves with the head); the camera mounting that best
reprojects those points onto their sightings (`cv2.solvePnPRansac` seeded with the nominal mounting,
then Levenberg-Marquardt on the inliers) is a first estimate. The arms' forward kinematics is not exact
either: every joint's zero is off by a little that the encoders do not show (a few tenths of a degree
move a ball by a millimetre or two), and a camera fitted to those points takes their error in. So the
final fit is a kinematic calibration: the camera's mounting and the zero offsets of the fourteen arm
joints together (`fit_mounting_and_zeros`: Gauss-Newton over the sightings' reprojection errors, the
balls' FK recomputed for the offset joints, and a Gaussian prior holding each offset near zero, since
an arm joint's offset is tenths of a degree and some of their combinations, such as the two first
shoulder pitches turning both arms alike about their common axis, no camera can tell from a moved
camera). What the arms' kinematics cannot show stays in the camera: the torso's zero (it turns the
camera and both arms alike) and the head joints' zeros (the head holds one pose, so they are part of
the mounting).

The result is the camera's optical frame in the nominal one (`correction`) and the arm joints'
estimated zero offsets (`zero_offsets`, which only the check below uses), kept in a calibration file
per robot setup (`setup_path`): the real robot's survives restarts; a simulated scene's is its own.
A calibration is reused while it is valid (same setup, same head pose, good quality) and while it
still fits: a camera knocked on its mount, or a robot whose joints were re-zeroed, keeps its file but
not its geometry, and a stale calibration misplaces the camera (6 randomised scenes given another
scene's file: 10-24 mm off, and 4 first presses of 6 missed; benchmarks/stale_calibration.py). So before it is reused, the hands show their
markers at the first CHECK_POSES calibration poses (1.8 s of the robot's time against the 8.7 of
a calibration), and a ball seen more than STALE_PX from where the stored calibration puts it sends the
robot through the whole calibration again (`check`).
"""
from __future__ import annotations

import json
import math
import os
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .drivers.base import Driver
from .kinematics import IKError
from .motion import go_home, move_tips_and_wait
from .perception.frames import project
from .perception.markers import centre_pixel, find_marker, hue_of

FORMAT = 2                   # 2: the arm joints' zero offsets are fitted with the mounting (`zero_offsets`)
MIN_POINTS = 12              # sightings needed for a calibration (each pose gives up to two)
MAX_RMS_PX = 1.5             # the fit's reprojection error: above this the sightings or the model are bad
RANSAC_PX = 3.0
MAX_CORRECTION_M = 0.05      # a camera further than this from its drawing is not mis-mounted, it is elsewhere
MAX_CORRECTION_DEG = 5.0
HEAD_TOLERANCE_RAD = 1e-3    # the head must look where it looked during calibration
SIGHTING_SIGMA_PX = 0.12     # a ball centre's noise per image axis: what the fit leaves when the joints are exact
ZERO_OFFSET_SIGMA_DEG = 0.12  # the prior on an arm joint's zero offset: a uniform +-0.2 deg's standard deviation
FK_STEP_RAD = 1e-5           # finite-difference step of the balls' FK Jacobians
CHECK_POSES = 2              # calibration poses at which a stored calibration is checked before reuse
STALE_PX = 3.0               # a ball seen further than this from where a stored calibration puts it: stale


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
    zero_offsets: dict[str, float] = field(default_factory=dict)   # rad per arm joint: true angle = encoder + this
    # This job's, never saved: what became of the setup's stored calibration ("reused" after its check,
    # "stale": it failed the check and this one was measured; "none" valid to check), and the check's
    # worst ball's distance from where the stored calibration puts it (px; None: no check, or no ball seen).
    stored: str = "none"
    checked_px: float | None = None
    not_kept: str | None = None     # why this one could not be written for the next job (None: kept, or not asked)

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
        zeros = np.degrees(list(self.zero_offsets.values())) if self.zero_offsets else np.zeros(1)
        return {"rms_px": round(self.rms_px, 3), "max_px": round(self.max_px, 3), "points": self.points,
                "sightings": self.sightings, "poses": self.poses, "offset_mm": round(self.offset_mm, 2),
                "rotation_deg": round(self.rotation_deg, 3), "sim_seconds": round(self.sim_seconds, 2),
                "zero_offsets_max_deg": round(float(np.abs(zeros).max()), 3),
                "stored": self.stored, "checked_px": None if self.checked_px is None else round(self.checked_px, 2)}

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")     # runs side by side (a bench's) each write their own
        kept = {k: v for k, v in asdict(self).items() if k not in ("stored", "checked_px", "not_kept")}
        tmp.write_text(json.dumps(kept, indent=1) + "\n")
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


def calibration_folder() -> Path:
    """Where the setups' calibrations live: $TYPIST_HOME/calibration (~/.typist)."""
    return Path(os.environ.get("TYPIST_HOME", Path.home() / ".typist")) / "calibration"


def setup_path(setup: str) -> Path:
    """Where a robot setup's calibration lives: calibration_folder()/SETUP.json."""
    return calibration_folder() / f"{setup}.json"


def store_problem() -> str | None:
    """Why no calibration could be kept in the store (None: it can), found by writing a scrap file there."""
    folder = calibration_folder()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except OSError as e:
        return f"cannot write {folder} ({e.strerror or e})"
    return None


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
    the nominal camera; where the image shows its centre, px: the blob's centroid less the perspective
    shift of a ball's image, at the depth FK gives)."""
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
            out[arm] = (local, centre_pixel(seen.uv, local[2], spec.radius, k))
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


@dataclass
class Sighting:
    """One ball seen: which arm's, the encoders' joint positions then, where the image shows its centre (px)."""
    arm: str
    q: dict[str, float]
    uv: np.ndarray


def _offset_joints(model) -> list[str]:
    """The fourteen arm joints whose zero offsets the fit estimates, left arm first (the torso's turns
    the camera and both arms alike: no fit to the arms can see it)."""
    return list(model.arms["left"].joints) + list(model.arms["right"].joints)


def _small_pose(x: np.ndarray) -> np.ndarray:
    """4x4 from a rotation vector and a translation (6,)."""
    out = np.eye(4)
    out[:3, :3] = cv2.Rodrigues(np.asarray(x[:3], float).reshape(3, 1))[0]
    out[:3, 3] = x[3:6]
    return out


def _balls_linearised(driver: Driver, sightings: list[Sighting], joints: list[str], zeros: np.ndarray,
                      jacobian: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Each ball's centre in the nominal camera frame of its moment with the arm joints at encoder +
    `zeros` (Nx3), and its Jacobian over all of `joints` (Nx3xJ, zero for the other arm's; all zero
    without `jacobian`, which costs seven more FK calls a sighting), by the robot's own model."""
    ik, model = driver.ik, driver.model
    col = {name: i for i, name in enumerate(joints)}
    centres, jac = np.zeros((len(sightings), 3)), np.zeros((len(sightings), 3, len(joints)))
    for n, s in enumerate(sightings):
        q = dict(s.q)
        arm_joints = model.arms[s.arm].joints
        for name in arm_joints:
            q[name] += zeros[col[name]]
        frame = model.markers[s.arm].frame
        at = ik.frame_poses(q, [model.camera.frame, frame])
        inv = np.linalg.inv(at[model.camera.frame])     # the arms do not move the head
        centres[n] = inv[:3, :3] @ at[frame][:3, 3] + inv[:3, 3]
        for name in arm_joints if jacobian else ():
            nudged = {**q, name: q[name] + FK_STEP_RAD}
            moved = inv[:3, :3] @ ik.frame_position(nudged, frame) + inv[:3, 3]
            jac[n, :, col[name]] = (moved - centres[n]) / FK_STEP_RAD
    return centres, jac


def _residuals(x: np.ndarray, correction: np.ndarray, zeros: np.ndarray, centres: np.ndarray, jac: np.ndarray,
               at: np.ndarray, uv: np.ndarray, k: np.ndarray, prior: float) -> np.ndarray:
    """The sightings' reprojection errors (px, flattened) and the offsets' prior residuals, for the
    mounting `correction` moved by x[:6] and the offsets `zeros` + x[6:] (the balls' FK linearised at `at`)."""
    inv = np.linalg.inv(correction @ _small_pose(x[:6]))
    offsets = zeros + x[6:]
    cam = (centres + jac @ (offsets - at)) @ inv[:3, :3].T + inv[:3, 3]
    pix = cam @ k.T
    return np.concatenate([(pix[:, :2] / pix[:, 2:3] - uv).ravel(), prior * offsets])


def fit_mounting_and_zeros(driver: Driver, sightings: list[Sighting], correction: np.ndarray,
                           sigma_px: float = SIGHTING_SIGMA_PX, sigma_deg: float = ZERO_OFFSET_SIGMA_DEG
                           ) -> tuple[np.ndarray, dict[str, float], np.ndarray]:
    """The camera mounting (from `correction`, the camera-only fit) and the arm joints' zero offsets that
    together best reproject the balls onto their sightings, with each offset held near zero by a
    Gaussian prior (`sigma_deg`, against the sightings' `sigma_px`). Gauss-Newton; the balls' FK is
    linearised in the offsets and linearised again where they end. Returns the correction, the offsets
    (rad per arm joint) and each sighting's reprojection error (Nx2 px)."""
    model = driver.model
    k = model.camera.intrinsics()
    joints = _offset_joints(model)
    uv = np.array([s.uv for s in sightings], float)
    prior = sigma_px / math.radians(sigma_deg)      # an offset of sigma_deg weighs as much as sigma_px
    zeros, correction = np.zeros(len(joints)), np.array(correction, float)
    n = 6 + len(joints)
    for _ in range(4):
        centres, jac = _balls_linearised(driver, sightings, joints, zeros)
        args = (centres, jac, zeros.copy(), uv, k, prior)
        for _ in range(20):
            r0 = _residuals(np.zeros(n), correction, zeros, *args)
            jm = np.empty((len(r0), n))
            for i in range(n):                      # central differences of the (cheap) linearised model
                step = np.zeros(n)
                step[i] = 1e-7
                jm[:, i] = (_residuals(step, correction, zeros, *args)
                            - _residuals(-step, correction, zeros, *args)) / 2e-7
            dx = np.linalg.lstsq(jm, -r0, rcond=None)[0]
            correction = correction @ _small_pose(dx[:6])
            zeros = zeros + dx[6:]
            if np.abs(dx).max() < 1e-10:
                break
        if np.abs(zeros - args[2]).max() < 1e-7:    # the FK was linearised where the offsets ended
            break
    error = _residuals(np.zeros(n), correction, zeros, *args)[:2 * len(sightings)].reshape(-1, 2)
    return correction, {name: float(v) for name, v in zip(joints, zeros)}, error


def show_markers(driver: Driver, targets: list[dict[str, np.ndarray]], progress=None, move=move_tips_and_wait
                 ) -> tuple[list[np.ndarray], list[np.ndarray], list[Sighting], int]:
    """The fingertips to each of `targets` in turn, the hands' balls sighted at each: their centres in the
    nominal camera frame, where the image shows them (px), the sightings, and how many poses were reached."""
    points, pixels, seen, poses = [], [], [], 0
    for i, tips in enumerate(targets):
        try:
            move(driver, tips)
        except IKError:
            continue                            # out of reach on this robot: the others suffice
        poses += 1
        q = driver.joint_positions()
        for arm, (centre, uv) in sight_markers(driver).items():
            points.append(centre)
            pixels.append(uv)
            seen.append(Sighting(arm, q, uv))
        if progress:
            progress(i + 1, len(targets))
    return points, pixels, seen, poses


def self_calibrate(driver: Driver, progress=None, move=move_tips_and_wait) -> CameraCalibration:
    """Show the markers at every calibration pose, fit the camera's mounting, go home. Raises
    CameraCalibrationError when the result would not be trustworthy. `progress(done, total)`;
    `move(driver, tips)` takes the fingertips to a pose (the learning environment jumps there)."""
    start = driver.time()
    k = driver.model.camera.intrinsics()
    go_home(driver)
    points, pixels, seen, poses = show_markers(driver, calibration_tips(driver), progress, move)
    go_home(driver)
    if len(points) < MIN_POINTS:
        raise CameraCalibrationError(f"saw the hand markers only {len(points)} times in {poses} poses "
                                     f"(need {MIN_POINTS}): are they on the hands and in the camera's view?")
    points, pixels = np.array(points), np.array(pixels)
    correction, inliers = solve_camera_pose(points, pixels, k)
    correction, zeros, error = fit_mounting_and_zeros(driver, [s for s, ok in zip(seen, inliers) if ok], correction)
    residual = np.linalg.norm(error, axis=1)
    q = driver.joint_positions()
    cal = CameraCalibration(
        correction=correction.tolist(), rms_px=float(np.sqrt(np.mean(residual ** 2))),
        max_px=float(residual.max()), points=int(inliers.sum()), sightings=len(points), poses=poses,
        head={name: float(q[name]) for name in driver.model.head_joints}, setup=driver.setup_id,
        sim_seconds=driver.time() - start, created=time.strftime("%Y-%m-%dT%H:%M:%S"), zero_offsets=zeros)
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


def reprojection_px(driver: Driver, cal: CameraCalibration, sightings: list[Sighting]) -> np.ndarray:
    """Each sighting's distance (px) from where `cal`, its mounting and its zero offsets, puts that ball."""
    k = driver.model.camera.intrinsics()
    joints = _offset_joints(driver.model)
    zeros = np.array([cal.zero_offsets.get(name, 0.0) for name in joints])
    centres, _ = _balls_linearised(driver, sightings, joints, zeros, jacobian=False)
    inv = np.linalg.inv(cal.matrix)
    pix = (centres @ inv[:3, :3].T + inv[:3, 3]) @ k.T
    return np.linalg.norm(pix[:, :2] / pix[:, 2:3] - np.array([s.uv for s in sightings]), axis=1)


def check(driver: Driver, cal: CameraCalibration, move=move_tips_and_wait) -> float | None:
    """How far off a stored calibration is now (px): the hands show their balls at the first CHECK_POSES
    calibration poses, and the worst sighting's distance from where `cal` puts it is returned; None
    where fewer than two balls were seen (too little to trust it on). Ends at home."""
    go_home(driver)
    _, _, seen, _ = show_markers(driver, calibration_tips(driver)[:CHECK_POSES], move=move)
    go_home(driver)
    return float(reprojection_px(driver, cal, seen).max()) if len(seen) >= 2 else None


def ensure_calibrated(driver: Driver, save: bool = True, progress=None, move=move_tips_and_wait
                      ) -> tuple[CameraCalibration, bool]:
    """Reuse the setup's valid calibration where its check says it still fits, or run the self-calibration
    (and keep it, with `save`); applies it to the driver. Returns (calibration, whether it was measured
    just now)."""
    path = setup_path(driver.setup_id)
    stored = CameraCalibration.load(path) if save else None
    checked = valid_for(stored, driver)
    off = check(driver, stored, move) if checked else None
    if off is not None and off <= STALE_PX:
        stored.stored, stored.checked_px = "reused", off
        apply(driver, stored)
        return stored, False
    cal = self_calibrate(driver, progress, move)
    cal.stored, cal.checked_px = ("stale" if checked else "none"), off
    if save:
        try:
            cal.save(path)
        except OSError as e:    # a store that cannot be written costs the next job a calibration, not this job
            cal.not_kept = f"cannot write {path} ({e.strerror or e})"
    apply(driver, cal)
    return cal, True
