import math

import numpy as np
import pytest

from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, reference_keys
from typist.perception.keyboard_detector import DetectionError, detect_keyboard, eq7_start_points


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_detector_finds_the_reference_keys_within_a_few_mm(sim, name):
    kb = builtin_keyboard(name)
    driver, truth = sim(kb, seed=9)
    det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(), driver.camera_pose())
    a, l = reference_keys(kb)
    pts = det.to_base(np.array([a.center, l.center]), kb.height_mm)
    for key, pt in zip((a, l), pts):
        assert np.linalg.norm(pt[:2] - truth.key_centre(key.index)[:2]) < 0.005
    assert abs(math.degrees(det.yaw - truth.pose.yaw)) < 1.0
    assert 0.95 < det.size_ratio < 1.05


def test_an_empty_table_is_reported():
    frame = np.full((480, 640, 3), 200, np.uint8)
    with pytest.raises(DetectionError, match="no keyboard"):
        detect_keyboard(frame, builtin_keyboard("A"), np.eye(3), np.eye(4))


def test_eq7_follows_the_paper():
    (ax, ay), (lx, ly) = eq7_start_points((120, 200, 240, 90))
    assert (ax, ay) == (120 + 240 / 12, 200 + 90 / 2)
    assert (lx, ly) == (120 + 240 / 2, 245)


def test_a_keyboard_of_another_shape_is_a_layout_error_not_a_pose(sim):
    from typist.perception.keyboard_detector import LayoutMismatch
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    with pytest.raises(LayoutMismatch, match="wrong keyboard layout"):
        detect_keyboard(driver.camera_frame(), builtin_keyboard("laptop-b"), driver.model.camera.intrinsics(),
                        driver.camera_pose())


def test_a_keyboard_turned_15_degrees_is_still_its_layout(sim):
    # Seen from the head, this board's right end is higher in the image than its left end's back
    # corner: ordering corners by height alone took both right corners for the back edge.
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, 10, yaw_range_deg=15.0)
    det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(), driver.camera_pose())
    assert abs(math.degrees(det.yaw - truth.pose.yaw)) < 1.0
