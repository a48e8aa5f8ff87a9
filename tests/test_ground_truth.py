"""The typing path (camera self-calibration, calibration, perception, closed loop, key frame, typing)
cannot reach the simulator's ground truth: with the truth replaced by a tripwire, calibration and typing
still work exactly; and no robot-facing module imports the simulator or touches its private state
(the world, its true camera mounting, the table's true height, the joints' true offsets)."""
import ast
from pathlib import Path

import pytest

from typist.calibrate import calibrate, look_again
from typist.drivers.robot_view import robot_view
from typist.drivers.sim_faults import parse_fault
from typist.editor import Editor
from typist.keyboard import builtin_keyboard
from typist.policies import get_policy, policy_names
from typist.typewriter import Typewriter

PACKAGE = Path(__file__).resolve().parents[1] / "typist"
TYPING_PATH = ["calibrate.py", "typewriter.py", "motion.py", "keyframe.py", "editor.py", "policies.py",
               "drivers/robot_view.py", "dry_run.py",
               "camera_calibration.py", "closed_loop.py", "perception/markers.py", "perception/self_model.py",
               "perception/keyboard_detector.py", "drivers/base.py", "learning/observation.py",
               "learning/networks.py", "learning/wrappers.py", "perception/frames.py", "perception/start_points.py",
               "perception/detector.py", "perception/cae.py", "perception/roi.py"]
# What only the simulator and its scoring may touch: SimWorld's and SimGroundTruth's private state.
SIMULATOR_STATE = {"_world", "_truth", "appearance", "unknowns", "camera_error", "joint_offsets", "true_tips",
                   "true_camera_pose", "link_pose", "tip_at", "_event_tips"}


class Tripwire:
    """Stands in for the world's truth: any read raises, and is recorded (a read whose error something
    caught and went on without still shows)."""

    def __init__(self):
        self.read = []

    def __getattr__(self, name):
        if name == "read":                  # (before __init__ has set it: copy, pickle)
            raise AttributeError(name)
        self.read.append(name)
        raise AssertionError(f"the typing path read the ground truth ({name})")


def test_the_robot_view_has_no_path_to_the_world(sim):
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    robot = robot_view(driver)
    for name in ("_world", "_truth", "render_overview", "jump_to", "_q_cmd", "__dict__"):
        with pytest.raises(AttributeError):
            getattr(robot, name)
    with pytest.raises(AttributeError):
        robot.keyboard = None
    assert robot.time() == driver.time() and robot.model is driver.model


def test_calibrate_and_type_with_the_ground_truth_cut_off(sim):
    """A randomised scene with faults injected: the camera self-calibration (through black frames), the
    table probe, the closed loop, keystroke feedback and the typing's handling of lost, late and doubled
    keystrokes and of a slow arm all run with the truth cut off, on the robot's view of the driver."""
    kb = builtin_keyboard("B")
    text = "Ground truth? None!"
    faults = [parse_fault(spec, kb, len(text)) for spec in ("camera:black@0", "lose@3", "late@8", "chatter:n", "lag:left")]
    driver, truth = sim(kb, seed=11, randomize=True, faults=faults)
    world = driver._world
    truth.faults.reached(0)
    saved, world._truth = world._truth, Tripwire()
    robot = robot_view(driver)
    cal = calibrate(robot, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    report = Typewriter(robot, kb, cal.frame, editor).type_text(
        text, progress=lambda typed: text.startswith(typed) and truth.faults.reached(len(typed)))
    world._truth = saved
    assert cal.success
    assert report.exact, report.typed
    assert all(f["injected"] for f in truth.faults.report()), truth.faults.report()
    # ... and the tripwire does trip when something does read the truth:
    world._truth = Tripwire()
    with pytest.raises(AssertionError, match="read the ground truth"):
        truth.key_centre(0)
    world._truth = saved


def test_a_bumped_keyboard_is_found_again_through_the_robot_view(sim):
    """(The bump itself moves the world's truth, so it runs without the tripwire; the robot still holds
    only its view of the driver, with no path to the truth.)"""
    kb = builtin_keyboard("C")
    text = "the quick brown fox"
    driver, truth = sim(kb, seed=1, randomize=True, faults=[parse_fault("bump@6:15,4", kb, len(text))])
    robot = robot_view(driver)
    cal = calibrate(robot, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    report = Typewriter(robot, kb, cal.frame, editor, look_again=lambda: look_again(robot, kb)).type_text(
        text, progress=lambda typed: text.startswith(typed) and truth.faults.reached(len(typed)))
    assert report.exact, report.typed


@pytest.mark.parametrize("policy", policy_names())
def test_every_policy_calibrates_with_the_ground_truth_cut_off(sim, policy):
    """The trained agents see only camera frames: with the truth behind a tripwire they still run, both
    arms press, and nothing read the truth (not even a read whose error was caught: the tripwire keeps
    count, so the run is the one it would be with the truth there)."""
    kb = builtin_keyboard("D")
    driver, _ = sim(kb, seed=5)
    world = driver._world
    saved, world._truth = world._truth, Tripwire()
    try:
        cal = calibrate(robot_view(driver), kb, get_policy(policy), save_camera=False)
        read = world._truth.read
    finally:
        world._truth = saved
    assert read == [] and set(cal.presses) == {"left", "right"}
    assert all(r.tip is not None for r in cal.presses.values())


@pytest.mark.parametrize("module", TYPING_PATH)
def test_typing_path_modules_do_not_import_the_simulator(module):
    tree = ast.parse((PACKAGE / module).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            imported.add(node.module or "")
            imported.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
    assert not any("sim" in name.split(".") or "SimGroundTruth" in name or "scoring" in name for name in imported)


@pytest.mark.parametrize("module", TYPING_PATH)
def test_typing_path_modules_do_not_touch_the_simulators_state(module):
    tree = ast.parse((PACKAGE / module).read_text())
    touched = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    assert not touched & SIMULATOR_STATE, touched & SIMULATOR_STATE
