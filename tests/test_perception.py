"""Frames, labels, and the shipped detector and CAE on frames they never saw."""
import numpy as np
import pytest

from typist.keyboard import builtin_keyboard
from typist.perception.cae import Encoder
from typist.perception.dataset import FrameSet, generate
from typist.perception.detector import Detector, box_iou
from typist.perception.frames import BOX_SCALE, CODE_SHAPE, FRAME_SIZE, intrinsics, pixel_to_plane, project
from typist.perception.start_points import start_points
from typist.robot_model import load_robot


@pytest.fixture(scope="module")
def frames():
    """Fresh randomised frames (seed 99: not a seed the shipped models were trained or measured on)."""
    return generate({"E": builtin_keyboard("E"), "laptop-b": builtin_keyboard("laptop-b")}, 24, seed=99,
                    frames_per_scene=4)


def test_labels_are_consistent(frames, tmp_path):
    assert frames.frames.shape == (24, FRAME_SIZE[1], FRAME_SIZE[0], 3) and frames.frames.dtype == np.uint8
    kb = frames.boxes[:, 0]
    assert frames.present[:, 0].all() and (kb[:, 2] > kb[:, 0]).all() and (kb[:, 3] > kb[:, 1]).all()
    # The true 'A' and 'L' lie inside the keyboard's box, left of each other as seen from the robot.
    for px, box in zip(frames.ref_px, kb * BOX_SCALE):
        assert (box[0] <= px[:, 0]).all() and (px[:, 0] <= box[2]).all() and px[0, 0] < px[1, 0]
    assert frames.present[:, 1:].mean() > 0.6        # hands are mostly in view over the keyboard
    # Frames of one scene share the pose; the file round-trips.
    same = frames.scene == frames.scene[0]
    assert np.allclose(frames.pose[same], frames.pose[0])
    frames.save(tmp_path / "f.npz")
    back = FrameSet.load(tmp_path / "f.npz")
    assert np.array_equal(back.frames, frames.frames) and list(back.keyboard) == list(frames.keyboard)


def test_projection_round_trip():
    model = load_robot()
    k = intrinsics(model.camera)
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]       # looking along +x, image y down
    pose[:3, 3] = [0.0, 0.0, 0.5]
    pts = np.array([[0.3, 0.1, -0.13], [0.4, -0.2, -0.13]])
    assert np.allclose(pixel_to_plane(project(pts, pose, k), pose, k, -0.13), pts, atol=1e-9)


def test_shipped_detector_finds_the_keyboard_on_new_frames(frames):
    det = Detector.load()
    boxes, prob = det.predict_batch(frames.frames)
    iou = box_iou(boxes[:, 0], frames.boxes[:, 0])
    assert np.median(iou) > 0.9 and iou.min() > 0.7
    assert (prob[:, 0] > 0.5).all()
    hands = frames.present[:, 1:]
    assert ((prob[:, 1:] > 0.5) == hands).mean() > 0.9


def test_fit_start_points_beat_eq7_on_a_compact_keyboard(frames):
    model = load_robot()
    k = intrinsics(model.camera)
    kb = builtin_keyboard("E")
    errs = {"eq7": [], "fit": []}
    for i in np.flatnonzero(frames.keyboard == "E"):
        box = frames.boxes[i, 0] * BOX_SCALE
        for rule in errs:
            pts = start_points(box, kb, frames.camera_pose[i], k, model.table_z, rule)
            errs[rule].append(np.linalg.norm(pts["right"][:2] - frames.ref_base[i, 1, :2]) * 1000)
    # Eq. 7 puts 'L' at the box's middle, far from where a 60% board has it; the fit does not.
    assert np.mean(errs["fit"]) < 25 < np.mean(errs["eq7"])


def test_shipped_cae_codes_are_40_by_68_and_reconstruct(frames):
    enc = Encoder.load()
    codes = enc.encode_batch(frames.frames)
    assert codes.shape == (len(frames), *CODE_SHAPE) == (24, 40, 68)
    assert codes.min() >= 0 and codes.max() <= 1 and codes.std() > 0.01
    rec = enc.reconstruct(frames.frames[:4]).astype(float)
    mse = np.mean((rec - frames.frames[:4]) ** 2) / 255 ** 2
    assert mse < 0.01, mse


@pytest.mark.parametrize("name, seed", [("A", 0), ("E", 1), ("laptop-a", 2)])
def test_calibration_can_locate_the_keyboard_with_the_learned_detector(sim, name, seed):
    from typist.calibrate import go_home, locate_keyboard
    kb = builtin_keyboard(name)
    driver, truth = sim(kb, seed)
    go_home(driver)
    det = locate_keyboard(driver, kb, "learned")
    assert np.hypot(det.x - truth.pose.x, det.y - truth.pose.y) < 0.015
    assert det.z == driver.model.table_z and det.yaw == 0.0         # a box cannot show the yaw


def test_training_smoke_runs_and_round_trips(frames, tmp_path):
    import torch

    from typist.perception.cae import train_cae
    from typist.perception.detector import train_detector
    det, history = train_detector(frames, frames, epochs=2, seed=0, width=8, log=lambda row: None)
    assert len(history) == 2 and history[1]["loss"] < history[0]["loss"]
    det.save(tmp_path / "det.pt", {"command": "test"})
    again = Detector.load(tmp_path / "det.pt")
    assert torch.load(tmp_path / "det.pt", weights_only=True)["config"] == {"width": 8}
    b1, _ = det.predict_batch(frames.frames[:3])
    b2, _ = again.predict_batch(frames.frames[:3])
    assert np.allclose(b1, b2, atol=1e-4)          # batch norm folded on load: same boxes
    assert again._compiled not in (None, False)    # ... from the compiled graph (oneDNN, packed weights)
    enc, history = train_cae(frames, frames, epochs=1, seed=0, width=8, log=lambda row: None)
    enc.save(tmp_path / "cae.pt", {"command": "test"})
    assert np.allclose(Encoder.load(tmp_path / "cae.pt").encode_batch(frames.frames[:2]),
                       enc.encode_batch(frames.frames[:2]), atol=1e-6)


@pytest.mark.parametrize("detector", ["opencv", "hybrid"])
def test_calibration_finds_the_keyboard_in_a_randomised_scene(sim, detector):
    """Seed 0's dark table in dim light defeated the old fixed threshold; with the camera's mounting and
    the table's height measured (1 deg and 4 mm off as set up), both detectors find the keyboard."""
    from typist.calibrate import go_home, locate_keyboard, measure_table
    from typist.camera_calibration import apply, self_calibrate
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, 0, randomize=True)
    apply(driver, self_calibrate(driver))
    driver.table_z = measure_table(driver)
    go_home(driver)
    det = locate_keyboard(driver, kb, detector)
    assert np.hypot(det.x - truth.pose.x, det.y - truth.pose.y) < 0.004
    assert abs(det.yaw - truth.pose.yaw) < np.radians(0.6)
