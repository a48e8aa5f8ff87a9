"""Camera self-calibration: the hands' markers at known poses recover a camera mounted off its drawing."""
import json
from dataclasses import replace

import numpy as np
import pytest

from typist.camera_calibration import (STALE_PX, CameraCalibration, CameraCalibrationError, apply,
                                       ensure_calibrated, self_calibrate, setup_path, valid_for)
from typist.drivers.sim_appearance import PLAIN
from typist.keyboard import builtin_keyboard
from typist.perception.frames import pixel_to_plane, project
from typist.scoring import camera_error


def plane_error_mm(driver, truth) -> float:
    """Mean distance, over the keyboard area of the key-top plane, between a point and where the robot's
    camera model puts what the true camera shows there."""
    k = driver.model.camera.intrinsics()
    xs, ys = np.meshgrid(np.linspace(0.22, 0.40, 4), np.linspace(-0.2, 0.2, 5))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, truth.table_z + 0.025)])
    back = pixel_to_plane(project(pts, truth.camera_pose(), k), driver.camera_pose(), k, pts[0, 2])
    return float(np.mean(np.linalg.norm(back - pts, axis=1)) * 1000)


def test_a_known_mounting_error_is_recovered(sim):
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, seed=2)
    # The camera 8 mm and about a degree off its drawing, in a plain scene: known, nothing else wrong.
    driver._world.apply_appearance(replace(PLAIN, camera_offset_m=(0.006, -0.004, 0.003),
                                           camera_rotation_deg=(0.8, -0.6, 0.5)))
    before_mm, before = plane_error_mm(driver, truth), camera_error(driver, truth)
    cal = self_calibrate(driver)
    apply(driver, cal)
    after = camera_error(driver, truth)
    assert cal.points >= 20 and cal.rms_px < 1.0 and cal.poses >= 12
    assert before["mm"] > 7 and before["deg"] > 1.0 and before_mm > 8
    assert after["mm"] < 2.0 and after["deg"] < 0.25, after
    assert plane_error_mm(driver, truth) < 1.5
    assert 7 < cal.offset_mm < 10 and 0.9 < cal.rotation_deg < 1.4     # what it measured is the injected error


def test_randomised_scene_camera_is_recovered_with_unknown_joint_offsets(sim):
    driver, truth = sim(builtin_keyboard("E"), seed=7, randomize=True)
    before = plane_error_mm(driver, truth)
    apply(driver, self_calibrate(driver))
    assert before > 5 and plane_error_mm(driver, truth) < 2.5


def test_calibration_file_is_reused_while_valid_and_refused_for_another_setup(sim, tmp_path, monkeypatch):
    monkeypatch.setenv("TYPIST_HOME", str(tmp_path))
    kb = builtin_keyboard("C")
    driver, _ = sim(kb, seed=4, randomize=True)
    cal, fresh = ensure_calibrated(driver)
    assert fresh and setup_path(driver.setup_id).is_file() and cal.stored == "none"
    again, fresh = ensure_calibrated(driver)
    assert not fresh and np.allclose(again.matrix, cal.matrix) and np.allclose(driver.camera_correction, cal.matrix)
    assert again.stored == "reused" and again.checked_px < 1.0      # its check: the balls where it puts them
    assert "stored" not in json.loads(setup_path(driver.setup_id).read_text())     # a job's, not the file's
    other, _ = sim(kb, seed=5, randomize=True)
    assert not valid_for(CameraCalibration.load(setup_path(driver.setup_id)), other)   # another scene's camera
    setup_path(driver.setup_id).write_text("{not json")
    assert CameraCalibration.load(setup_path(driver.setup_id)) is None               # unreadable: measured anew


def test_a_stored_calibration_that_no_longer_fits_is_measured_again(sim, tmp_path, monkeypatch):
    """The file says this setup, the head looks where it looked, the fit was good: but the camera has been
    knocked since (here: another scene's camera under the same setup's name). Its check sees the balls far
    from where it puts them, and the robot calibrates again instead of putting the keys centimetres off."""
    monkeypatch.setenv("TYPIST_HOME", str(tmp_path))
    kb = builtin_keyboard("B")
    first, _ = sim(kb, seed=8, randomize=True)
    ensure_calibrated(first)
    moved, truth = sim(kb, seed=9, randomize=True)
    moved.setup_id = first.setup_id
    assert valid_for(CameraCalibration.load(setup_path(first.setup_id)), moved)     # nothing else tells
    cal, fresh = ensure_calibrated(moved)
    assert fresh and cal.stored == "stale" and cal.checked_px > STALE_PX
    assert camera_error(moved, truth)["mm"] < 2.0
    assert ensure_calibrated(moved)[0].stored == "reused"                 # the new one, kept, fits


def test_without_markers_in_view_it_refuses(sim, monkeypatch):
    driver, _ = sim(builtin_keyboard("A"), seed=0)
    monkeypatch.setattr("typist.camera_calibration.find_marker", lambda *a, **k: None)
    with pytest.raises(CameraCalibrationError, match="saw the hand markers only 0 times"):
        self_calibrate(driver)
