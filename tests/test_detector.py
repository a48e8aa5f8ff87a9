import math
from pathlib import Path

import numpy as np
import pytest

from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, reference_keys
from typist.perception.keyboard_detector import DetectionError, detect_keyboard, eq7_start_points


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_detector_finds_the_reference_keys_within_a_few_mm(sim, name):
    kb = builtin_keyboard(name)
    driver, truth = sim(kb, seed=9)
    det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(), driver.camera_pose(),
                          driver.table_z)
    a, l = reference_keys(kb)
    pts = det.to_base(np.array([a.center, l.center]), kb.height_mm)
    for key, pt in zip((a, l), pts):
        assert np.linalg.norm(pt[:2] - truth.key_centre(key.index)[:2]) < 0.005
    assert abs(math.degrees(det.yaw - truth.pose.yaw)) < 1.0
    assert 0.95 < det.size_ratio < 1.05 and det.mismatch < 0.05


def test_an_empty_table_is_reported(sim):
    driver, _ = sim(builtin_keyboard("A"))
    frame = np.full((480, 640, 3), 200, np.uint8)
    with pytest.raises(DetectionError, match="no keyboard"):
        detect_keyboard(frame, builtin_keyboard("A"), driver.model.camera.intrinsics(), driver.camera_pose(),
                        driver.table_z)


def test_eq7_follows_the_paper():
    (ax, ay), (lx, ly) = eq7_start_points((120, 200, 240, 90))
    assert (ax, ay) == (120 + 240 / 12, 200 + 90 / 2)
    assert (lx, ly) == (120 + 240 / 2, 245)


def test_a_keyboard_of_another_shape_is_a_layout_error_not_a_pose(sim):
    from typist.perception.keyboard_detector import LayoutMismatch
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    with pytest.raises(LayoutMismatch, match="wrong keyboard layout"):
        detect_keyboard(driver.camera_frame(), builtin_keyboard("laptop-b"), driver.model.camera.intrinsics(),
                        driver.camera_pose(), driver.table_z)


def test_nothing_a_keyboards_size_is_no_keyboard_not_a_wrong_layout(sim):
    """A table with only a sliver on it unlike the table (a black keyboard on a black table in dim light
    leaves one at the table's edge, the keyboard itself under the threshold): "no keyboard stands out",
    a failed calibration, not "wrong keyboard layout?", which sent the user to check the layout file."""
    from typist.perception.keyboard_detector import LayoutMismatch, _area_mask
    driver, _ = sim(builtin_keyboard("A"), seed=0)
    k, pose = driver.model.camera.intrinsics(), driver.camera_pose()
    frame = driver.camera_frame()
    area = _area_mask(frame.shape[:2], k, pose, driver.table_z)
    noise = np.random.default_rng(0).normal(0, 2, frame.shape)
    frame = np.clip(np.median(frame[area], axis=0) + noise, 0, 255).astype(np.uint8)      # the table alone
    frame[np.nonzero(area)[0].max() - 45:np.nonzero(area)[0].max() - 35] = 200              # and a sliver
    with pytest.raises(DetectionError, match="no keyboard in view stands out") as raised:
        detect_keyboard(frame, builtin_keyboard("A"), k, pose, driver.table_z)
    assert not isinstance(raised.value, LayoutMismatch)


def test_a_keyboard_turned_15_degrees_is_still_its_layout(sim):
    # Seen from the head, this board's right end is higher in the image than its left end's back
    # corner: ordering corners by height alone took both right corners for the back edge.
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, 10, yaw_range_deg=15.0)
    det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(), driver.camera_pose(),
                          driver.table_z)
    assert abs(math.degrees(det.yaw - truth.pose.yaw)) < 1.0


def test_a_light_keyboard_on_a_dark_table_is_found(sim, tmp_path):
    """KLE's own colours (a light case from `backcolor`, light keycaps from `c`) are what the camera
    sees; on a dark table the keyboard is the light blob."""
    from dataclasses import replace

    from typist.drivers.sim_appearance import PLAIN
    kb = _recoloured("C", case="#e6e6e0", keys="#f4f4f0", path=tmp_path / "light.json")
    assert kb.case_color[0] > 0.85 and all(key.color is not None and key.color[0] > 0.9 for key in kb.keys)
    driver, truth = sim(kb, seed=4)
    driver._world.apply_appearance(replace(PLAIN, table_rgba=(0.15, 0.13, 0.12, 1.0)))
    frame = driver.camera_frame()
    assert frame.mean() < 120          # mostly dark table
    _assert_reference_keys_found(frame, kb, driver, truth)


def test_keyboard_layout_editors_default_colours_on_the_default_table(sim, tmp_path):
    """KLE's own defaults (a #eeeeee case, #cccccc keys) on the plain scene's beige table: the keys are
    hardly unlike the table, only the case's rim stands out, and what it encloses is the keyboard."""
    kb = _recoloured("A", case="#eeeeee", keys="#cccccc", path=tmp_path / "kle_defaults.json")
    driver, truth = sim(kb, seed=0)
    _assert_reference_keys_found(driver.camera_frame(), kb, driver, truth)


def test_a_case_the_tables_colour_is_found_by_its_keys(sim, tmp_path):
    """A case the camera cannot tell from the table (the public Symbolics sample's grey on the plain
    scene's beige) leaves only the key field in the blob: the case fit explained 77% of it and the
    layout was refused as the wrong one. The key field's own outline places the keyboard."""
    from typist.drivers.sim import TABLE_COLOR
    table = "#" + "".join(f"{round(c * 255):02x}" for c in TABLE_COLOR[:3])
    kb = _recoloured("A", case=table, keys="#474644", path=tmp_path / "table_coloured.json")
    driver, truth = sim(kb, seed=3)
    _assert_reference_keys_found(driver.camera_frame(), kb, driver, truth)


def test_a_black_keyboard_on_a_black_table_is_found_whole(sim, tmp_path):
    """Black keys and case (the public Stealth Black sample's) on a nearly black table: the part of the
    keyboard in less light fell under the threshold, the blob came out short and the layout was
    refused as the wrong one. What touches the blob and is half as unlike the table is keyboard too."""
    from dataclasses import replace

    from typist.drivers.sim_appearance import PLAIN
    from typist.calibrate import calibrate
    from typist.drivers.robot_view import robot_view
    from typist.policies import get_policy
    from typist.scoring import frame_error
    kb = _recoloured("A", case="#222222", keys="#282828", path=tmp_path / "black.json")
    driver, truth = sim(kb, seed=1)
    driver._world.apply_appearance(replace(PLAIN, table_rgba=(0.1, 0.1, 0.1, 1.0)))
    det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(), driver.camera_pose(),
                          driver.table_z)
    # Its front face is lost in the table too, so the case's fit sits about 7 mm back: the reference
    # presses still land on 'A' and 'L' (typing refits the frame from the keys it confirms).
    a, l = reference_keys(kb)
    pts = det.to_base(np.array([a.center, l.center]), kb.height_mm)
    assert all(np.linalg.norm(pt[:2] - truth.key_centre(k.index)[:2]) < 0.01 for k, pt in zip((a, l), pts))
    cal = calibrate(robot_view(driver), kb, get_policy("scripted"), save_camera=False)
    assert cal.success and frame_error(cal, truth, kb)["mm"] < 9.0


def test_dark_keys_under_a_light_row_on_a_dark_table_are_found(sim, tmp_path):
    """A light number row over dark keys and a dark case on a dark green table (the public Televideo
    sample's colours): the light row set the threshold, the dark keys fell under it, and the row alone
    was smaller than the table's far edge, so calibration stopped with "no keyboard in view". The
    region the light row seeds at half the contrast is the keyboard."""
    from dataclasses import replace

    from layouts import ansi_60_rows, write_layout

    from typist.drivers.sim_appearance import PLAIN
    from typist.keyboard import load_keyboard
    rows = ansi_60_rows()
    rows[0].insert(0, {"c": "#848779"})
    rows[1].insert(0, {"c": "#2a3233"})
    kb = load_keyboard(write_layout(tmp_path, [{"backcolor": "#151a21"}, *rows]))
    driver, truth = sim(kb, seed=0)
    driver._world.apply_appearance(replace(PLAIN, table_rgba=(0.093, 0.162, 0.148, 1.0)))
    _assert_reference_keys_found(driver.camera_frame(), kb, driver, truth)


def test_a_case_rim_near_the_tables_colour_is_grown_from_the_tables_noise(sim, tmp_path):
    """The public Symbolics 364000 sample's light case and grey keys on a randomised scene's beige table
    (seed 80): at half the contrast the hysteresis left the case's front and left rim out, the case
    explained 78% of the blob and the layout was refused. Grown again from three times the table's
    noise, the blob is the whole keyboard. (The detector alone, on the true camera and table.)"""
    kb = _recoloured("A", case="#B1B1A3", keys="#93928A", path=tmp_path / "symbolics_colours.json")
    driver, truth = sim(kb, seed=80, randomize=True)
    _assert_reference_keys_found(driver.camera_frame(), kb, driver, truth, true_camera=True)


def test_rows_apart_on_a_case_the_tables_colour_are_joined(sim, tmp_path):
    """Dark brown keys on a near-black case (the public GB Retro DSA sample's colours) on a randomised
    scene's black table in dim light (seed 87): the case is lost in the table, so the F-row stands
    apart from the other rows, the blob was the rows below it, and 31% stayed unexplained by the case
    and by the key field: refused as the wrong layout. The regions a key's gap away join the blob."""
    kb = _recoloured("A", case="#222222", keys="#483527", path=tmp_path / "retro_colours.json")
    driver, truth = sim(kb, seed=87, randomize=True)
    _assert_reference_keys_found(driver.camera_frame(), kb, driver, truth, true_camera=True)


def test_a_sliver_is_not_explained_by_a_keyboard_laid_off_it(sim):
    """Whatever of a silhouette falls outside the blob's window is unexplained too: counting only the
    window, a full-size case laid mostly off an 8-pixel sliver (on a black table in dim light, a sliver
    of the robot's body, the black keyboard itself under the threshold) fitted it "7% unexplained" and
    was taken for the keyboard, 115 mm from it."""
    from typist.perception.keyboard_detector import _CaseModel, _fit
    kb = builtin_keyboard("A")
    driver, _ = sim(kb, seed=0)
    target = np.zeros((56, 348), np.float32)        # the sliver's box and the window's margin
    target[24:32, 24:324] = 1.0
    origin = np.array([150.0, 380.0])
    ys, xs = np.nonzero(target)
    model = _CaseModel(kb, driver.model.camera.intrinsics(), driver.camera_pose(), driver.table_z)
    _, mismatch, _, _ = _fit(model, target, origin, xs + origin[0], ys + origin[1], (640, 480))
    assert mismatch > 0.5


def _recoloured(builtin: str, case: str, keys: str, path: Path):
    """A built-in keyboard's KLE file with its case (`backcolor`) and every keycap (`c`) recoloured."""
    import json

    from typist.keyboard import load_keyboard
    layout = json.loads((Path(__file__).resolve().parents[1] / "typist" / "keyboards" / f"{builtin}.json").read_text())
    layout[0]["backcolor"] = case
    layout[1].insert(0, {"c": keys})
    path.write_text(json.dumps(layout))
    return load_keyboard(path)


def _assert_reference_keys_found(frame, kb, driver, truth, true_camera=False):
    """The keyboard fit from `frame` puts 'A' and 'L' within 3 mm of their true centres (`true_camera`:
    the detector alone, given the true camera pose and table height, as a randomised scene's are not
    the robot's until it calibrates)."""
    world = driver._world
    pose, table_z = (world.true_camera_pose(), world.table_z) if true_camera else (driver.camera_pose(), driver.table_z)
    det = detect_keyboard(frame, kb, driver.model.camera.intrinsics(), pose, table_z)
    a, l = reference_keys(kb)
    for key, pt in zip((a, l), det.to_base(np.array([a.center, l.center]), kb.height_mm)):
        assert np.linalg.norm(pt[:2] - truth.key_centre(key.index)[:2]) < 0.003
