"""The typing path (camera self-calibration, calibration, perception, closed loop, key frame, typing)
cannot reach the simulator's ground truth: with the truth replaced by a tripwire, calibration and typing
still work exactly; and no robot-facing module imports the simulator or touches its private state
(the world, its true camera mounting, the table's true height, the joints' true offsets)."""
import ast
from pathlib import Path

import pytest

from typist.calibrate import calibrate
from typist.editor import Editor
from typist.keyboard import builtin_keyboard
from typist.policies import get_policy
from typist.typewriter import type_text

PACKAGE = Path(__file__).resolve().parents[1] / "typist"
TYPING_PATH = ["calibrate.py", "typewriter.py", "motion.py", "keyframe.py", "editor.py", "policies.py",
               "camera_calibration.py", "closed_loop.py", "perception/markers.py", "perception/self_model.py",
               "perception/keyboard_detector.py", "drivers/base.py", "learning/observation.py",
               "learning/networks.py", "learning/wrappers.py", "perception/frames.py", "perception/start_points.py",
               "perception/detector.py", "perception/cae.py", "perception/roi.py"]
# What only the simulator and its scoring may touch: SimWorld's and SimGroundTruth's private state.
SIMULATOR_STATE = {"_world", "_truth", "appearance", "unknowns", "camera_error", "joint_offsets", "true_tips",
                   "true_camera_pose", "link_pose", "tip_at", "_event_tips"}


class Tripwire:
    def __getattr__(self, name):
        raise AssertionError(f"the typing path read the ground truth ({name})")


def test_calibrate_and_type_with_the_ground_truth_cut_off(sim):
    """A randomised scene: the camera self-calibration, the table probe, the closed loop and keystroke
    feedback all run with the truth cut off."""
    kb = builtin_keyboard("B")
    driver, truth = sim(kb, seed=11, randomize=True)
    world = driver._world
    saved, world._truth = world._truth, Tripwire()
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    report = type_text(driver, kb, cal.frame, "Ground truth? None!", editor)
    world._truth = saved
    assert cal.success
    assert report.exact, report.typed
    # ... and the tripwire does trip when something does read the truth:
    world._truth = Tripwire()
    with pytest.raises(AssertionError, match="read the ground truth"):
        truth.key_centre(0)
    world._truth = saved


@pytest.mark.parametrize("policy", ["hddpg", "ddpg", "dql"])
def test_learned_policies_calibrate_with_the_ground_truth_cut_off(sim, policy):
    """The trained agents see only camera frames: with the truth behind a tripwire they still run (and
    press exactly as they do with it, same seed)."""
    kb = builtin_keyboard("D")
    runs = []
    for cut in (False, True):
        driver, _ = sim(kb, seed=5)
        world = driver._world
        saved = world._truth
        if cut:
            world._truth = Tripwire()
        cal = calibrate(driver, kb, get_policy(policy), save_camera=False)
        world._truth = saved
        runs.append((cal.pressed, {a: None if r.tip is None else r.tip.round(6).tolist() for a, r in cal.presses.items()}))
    assert runs[0] == runs[1]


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
