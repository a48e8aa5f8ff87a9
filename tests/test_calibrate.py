"""Calibration's own measurements: the table by touch, and keystroke feedback after a wrong key."""
from dataclasses import dataclass

import numpy as np
import pytest

from typist.calibrate import calibrate, measure_table
from typist.drivers.sim_appearance import Unknowns
from typist.editor import Editor
from typist.keyboard import builtin_keyboard
from typist.policies import get_policy
from typist.motion import move_tips_and_wait, press_once
from typist.robot_model import ARMS
from typist.scoring import frame_error
from typist.typewriter import type_text


@pytest.mark.parametrize("dz", [0.017, -0.019])
def test_the_table_is_found_by_touch(sim, dz):
    kb = builtin_keyboard("D")
    driver, truth = sim(kb, seed=1)
    driver._world.set_pose(truth.pose, Unknowns(dz))
    assert abs(truth.table_z - driver.model.table_z - dz) < 1e-9
    assert abs(measure_table(driver) - truth.table_z) < 0.001


def test_a_keyboard_case_under_one_arms_home_point_is_not_taken_for_the_table(sim, tmp_path):
    """A layout 490 mm wide with its letters on the right (a numpad-on-the-left board), turned 13 deg:
    its case reaches under the left arm's home point, where the table used to be touched. The finger
    met the case 14 mm over the table, the keyboard seen from that height came out 10 mm off and its
    keys beyond the presses' reach: calibration failed. Both arms touch, and the lower is the table."""
    from layouts import write_layout

    from typist.keyboard import load_keyboard
    letters = [["Q", "W", "E", "R", "T", "Y", "U", "I", "O", "P", {"w": 2}, "Backspace"],
               ["A", "S", "D", "F", "G", "H", "J", "K", "L"], ["X", "C", "V", "B", "N", "M"]]
    kb = load_keyboard(write_layout(tmp_path, [{"name": "numpad-left"}, *[[{"x": 12.6}, *row] for row in letters],
                                               [{"x": 14.6, "w": 6}, ""], [{"y": 1.6}, "Z"]]))
    driver, truth = sim(kb, seed=4, yaw_range_deg=15.0)
    assert abs(measure_table(driver) - truth.table_z) < 0.001
    assert any("the table is the lower" in r["what"] for r in driver.incidents), driver.incidents
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    assert cal.success and frame_error(cal, truth, kb)["mm"] < 1.5


@dataclass(frozen=True)
class OneKeyRight:
    """Presses one key pitch to the right of its start points: a first press that hits 'S' and ';'."""
    name: str = "one-key-right"
    detector: str = "opencv"

    def press_reference_keys(self, driver, keyboard, detection, tips):
        right = detection.to_base(np.array([[keyboard.pitch[0], 0.0], [0.0, 0.0]]), 0.0)
        shift = np.array([*(right[0, :2] - right[1, :2]), 0.0])
        move_tips_and_wait(driver, {arm: tips[arm] + shift for arm in ARMS})
        return {arm: press_once(driver, arm, keyboard.actuation_mm / 1000) for arm in ARMS}


def test_a_wrong_reference_key_is_recovered_by_feedback(sim):
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, seed=6, randomize=True)
    cal = calibrate(driver, kb, OneKeyRight(), save_camera=False)
    assert not cal.success and cal.pressed == {"left": "s", "right": ";"}     # the paper's metric: failed
    assert cal.success_after_retries and len(cal.retries) == 2
    assert [r.event.name for r in cal.retries] == ["a", "l"]
    assert {"s", ";"} <= {ev.name for ev in cal.events if ev.down}         # the typist erases them later
    # ... in the order the keyboard reported them (the arms press together; the editor is the computer)
    assert [ev.time for ev in cal.events] == sorted(ev.time for ev in cal.events)
    # The frame is in the arms' own coordinates (their joints are a little off, as randomised): against
    # the truth it is a few mm off, but it types exactly.
    assert frame_error(cal, truth, kb)["mm"] < 8.0
    editor = Editor(kb)
    editor.feed(cal.events)
    assert type_text(driver, kb, cal.frame, "flask", editor).typed == "flask"


def test_without_retries_the_wrong_key_stays(sim):
    kb = builtin_keyboard("A")
    driver, _ = sim(kb, seed=6, randomize=True)
    cal = calibrate(driver, kb, OneKeyRight(), retries=0, save_camera=False)
    assert not cal.success and not cal.success_after_retries and not cal.retries
    assert cal.frame is not None        # two other keys still fix a key frame


def test_a_keyboard_higher_than_told_where_the_table_cannot_be_touched(sim, monkeypatch):
    """The real robot cannot touch the table; it is told its height (robot.yaml). A keyboard standing
    8 mm higher registers 'A' and 'L' 4 mm into their presses, which ignored any key-down before 5 mm
    (a late report of an earlier press) and failed; a reference key counts from 1 mm of descent."""
    kb = builtin_keyboard("A")
    driver, truth = sim(kb, seed=6)
    monkeypatch.setattr(type(driver), "senses_contact", False)
    driver._world.set_pose(truth.pose, Unknowns(0.008))
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    assert cal.success and all(r.extension < 0.005 for r in cal.presses.values())


@dataclass(frozen=True)
class EarlyKeys:
    """Presses whose keys went down before the fingers could have reached the key tops (none counted)."""
    name: str = "early-keys"
    detector: str = "opencv"

    def press_reference_keys(self, driver, keyboard, detection, tips):
        from typist.drivers.base import KeyEvent
        from typist.motion import PressResult
        caps = keyboard.find("caps lock")
        return {arm: PressResult(arm, None, None, 0.0, [KeyEvent(caps.index, caps.name, True, driver.time())])
                for arm in ARMS}


def test_keys_down_before_the_presses_could_reach_them_are_said_so(sim):
    kb = builtin_keyboard("C")
    driver, _ = sim(kb, seed=2)
    cal = calibrate(driver, kb, EarlyKeys(), retries=0, save_camera=False)
    assert not cal.success_after_retries
    assert cal.reason.startswith("keys registered before the fingers could have reached the key tops ('caps lock')")
