"""The real-robot driver end to end over real ROS 1 (Debian's roscore and rospy), against the ROBOTIS
framework emulator (typist.emulator: the framework's semantics over the PyBullet THORMANG3). Nothing
stands between typist and the ROS graph: the emulator is the only stand-in, for the robot itself.

Skipped where ROS 1 is not installed (the README's test command on a fresh machine); `.ci/ros-e2e`
installs it and sets TYPIST_REQUIRE_ROS=1, under which a missing ROS fails instead of skipping."""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest

REQUIRED = os.environ.get("TYPIST_REQUIRE_ROS") == "1"
try:
    import rosgraph
    import rospy  # noqa: F401
    HAVE_ROS = shutil.which("roscore") is not None
except ImportError:
    HAVE_ROS = False
if not HAVE_ROS:
    if REQUIRED:
        raise RuntimeError("TYPIST_REQUIRE_ROS=1 but ROS 1 (rospy, roscore) is not installed")
    pytest.skip("ROS 1 is not installed here (Debian: python3-rospy, rosmaster, ...; .ci/ros-e2e installs it)",
                allow_module_level=True)

PANGRAM = "The quick brown fox jumps over the lazy dog."
KEY_TOPIC = "/typist/emulator/keyboard"
FAULT_TOPIC = "/typist/emulator/fault"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    """A real ROS master (roscore) on a free port, its logs in a temporary folder."""
    home = tmp_path_factory.mktemp("ros_home")
    port = free_port()
    env = {**os.environ, "ROS_HOME": str(home), "ROS_LOG_DIR": str(home / "log")}
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    uri = f"http://localhost:{port}"
    deadline = time.monotonic() + 30
    while not rosgraph.is_master_online(uri):
        if time.monotonic() > deadline or core.poll() is not None:
            core.kill()
            pytest.fail("roscore did not start")
        time.sleep(0.2)
    yield uri, env
    core.terminate()
    core.wait(10)


class Emulator:
    def __init__(self, uri, env, keyboard="E", seed=3, randomize=False):
        self.proc = subprocess.Popen([sys.executable, "-m", "typist.emulator", "--keyboard", keyboard, "--seed",
                                      str(seed), "--ros-master", uri, *(["--randomize"] if randomize else [])],
                                     env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, start_new_session=True)
        line = self.proc.stdout.readline()
        if "emulator running" not in line:
            self.stop()
            pytest.fail(f"the emulator did not start: {line}")

    def stop(self):
        """Kill the emulator as a robot dies: at once, all of it (its joint-state process too)."""
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait(10)


@pytest.fixture
def emulator(master):
    started = []

    def start(**kw):
        started.append(Emulator(*master, **kw))
        return started[-1]
    yield start
    for emu in started:
        emu.stop()


def typist_cli(uri, env, *args, timeout=600, home=None):
    """`typist ARGS --robot thormang3 ... --json` in its own process, as a user runs it (its calibrations
    in `home`, by default the ROS home's)."""
    cmd = [sys.executable, "-m", "typist.cli", *args, "--robot", "thormang3", "--ros-master", uri,
           "--key-topic", KEY_TOPIC, "--json"]
    return subprocess.Popen(cmd, env={**env, "TYPIST_HOME": str(home or env["ROS_HOME"])}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def finish(proc, timeout=600):
    out, err = proc.communicate(timeout=timeout)
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    return proc.returncode, (json.loads(out.strip().splitlines()[-1]) if out.strip() else None), lines


def test_calibrate_then_type_the_pangram_exactly(master, emulator):
    uri, env = master
    # Seed 1: its left arm presses 'h' across the split from the edge of its reach with the torso as it
    # stands, which stopped typing at "T" before the press could turn the torso (stop 43).
    emulator(seed=1)
    code, cal, errors = finish(typist_cli(uri, env, "calibrate", "--keyboard", "E", "--policy", "scripted"))
    # The key frame typing needs. (The paper's strict success, nothing else registered, is not asked:
    # the emulator's kinematic arm now and then bounces a key twice; docs/real-robot.md.)
    assert code == 0 and cal["success_after_retries"], (cal, errors)
    assert cal["camera"]["points"] >= 12 and cal["error_mm"] == {"left": None, "right": None}   # no truth there
    code, run, errors = finish(typist_cli(uri, env, "type", PANGRAM, "--keyboard", "E"))
    assert code == 0 and run["exact"], (json.dumps(run), errors)
    assert run["camera"]["stored"] == "reused" and run["camera"]["checked_px"] < 1.0    # checked over ROS
    link = run["link"]
    print("link:", link, "wpm:", run["wpm"])
    assert link["joint_state_hz"] > 60 and link["camera_fps"] > 3
    assert link["command_latency_ms"] is not None and link["command_latency_ms"] < 200


def test_a_table_16_mm_higher_than_set_up_is_found_by_touch(master, emulator):
    """The real robot has no force sensor, but its encoders show a finger the table stopped: calibration
    touches the table as in the simulator. Until stop 45 it trusted robot.yaml's height, and a table
    more than about 9 mm higher failed calibration ("keys registered before the fingers could have
    reached the key tops"); the emulator's arm passed through the table then."""
    from typist.drivers.sim import scene_unknowns
    from typist.robot_model import load_robot
    uri, env = master
    seed = 105
    model = load_robot()
    dz = scene_unknowns(seed, model).table_dz_m
    assert dz > 0.015                   # (the scene this test is about)
    emulator(seed=seed, randomize=True)
    code, cal, errors = finish(typist_cli(uri, env, "calibrate", "--keyboard", "E", "--policy", "scripted"))
    assert code == 0 and cal["success_after_retries"], (cal, errors)
    assert abs(cal["table_z_m"] - (model.table_z + dz)) < 0.003, (cal["table_z_m"], model.table_z + dz)


def test_a_dry_run_over_ros_presses_nothing(master, emulator):
    """The bring-up's dry run (docs/real-robot.md, step 5) over ROS: calibration's motions run through
    with the fingertips kept 20 mm over the key tops, and the keyboard reports no key."""
    uri, env = master
    emulator()
    code, cal, errors = finish(typist_cli(uri, env, "calibrate", "--keyboard", "E", "--policy", "scripted",
                                          "--dry-run-mm", "20"))
    assert code == 0, (cal, errors)
    assert cal["dry_run"]["registered"] == [] and cal["pressed"] == {"left": None, "right": None}
    assert cal["dry_run"]["lowest_mm"] >= 20 - 0.5 and cal["safety"]["violations"] == 0


def test_direct_control_mode_does_not_move_and_the_driver_never_asks_for_it(master, emulator):
    """In DirectControlMode the framework stores and echoes goals but writes none: the arm stays."""
    from typist.drivers.ros.bus import RospyBus
    uri, _ = master
    emulator()
    bus = RospyBus(uri)
    present, goals, modes = {}, {}, []
    bus.subscribe("/robotis/present_joint_states", "sensor_msgs/JointState",
                  lambda m: present.update(zip(m["name"], m["position"])))
    bus.subscribe("/robotis/goal_joint_states", "sensor_msgs/JointState",
                  lambda m: goals.update(zip(m["name"], m["position"])))
    bus.subscribe("/robotis/set_control_mode", "std_msgs/String", lambda m: modes.append(m["data"]))
    try:
        bus.call("/robotis/set_present_joint_ctrl_modules", "robotis_controller_msgs/SetJointModule",
                 {"joint_name": ["l_arm_el_y"], "module_name": ["none"]})
        bus.publish("/robotis/set_control_mode", "std_msgs/String", {"data": "DirectControlMode"}, wait=True)
        time.sleep(0.3)
        deadline = time.monotonic() + 10.0      # the subscription may take a moment to connect
        while "l_arm_el_y" not in present and time.monotonic() < deadline:
            time.sleep(0.05)
        before = present["l_arm_el_y"]
        for _ in range(60):
            bus.publish("/robotis/set_joint_states", "sensor_msgs/JointState",
                        {"name": ["l_arm_el_y"], "position": [before - 0.3]})
            time.sleep(0.008)
        time.sleep(0.2)
        assert goals["l_arm_el_y"] == pytest.approx(before - 0.3)      # stored and echoed ...
        assert present["l_arm_el_y"] == pytest.approx(before, abs=1e-6)    # ... and nothing moved
        bus.publish("/robotis/set_control_mode", "std_msgs/String", {"data": "MotionModuleMode"})
        time.sleep(0.3)
        assert present["l_arm_el_y"] == pytest.approx(before - 0.3, abs=1e-3)   # the same goal moves it now
        # A whole calibration by typist's driver, listened to: it selects MotionModuleMode, never Direct.
        modes.clear()
        code, cal, errors = finish(typist_cli(uri, master[1], "calibrate", "--keyboard", "E", "--policy", "scripted",
                                              "--no-camera-calibration"))
        assert code == 0, errors
        assert modes and set(modes) == {"MotionModuleMode"}
    finally:
        bus.close()


def test_a_second_connection_in_the_same_process_works(master, emulator):
    import time as t

    from typist.drivers.ros.bus import RospyBus, TopicKeyInput
    from typist.drivers.thormang3 import Thormang3Driver
    from typist.keyboard import builtin_keyboard
    uri, _ = master
    emulator()
    for _ in range(2):
        bus = RospyBus(uri)
        driver = Thormang3Driver(bus, builtin_keyboard("E"), TopicKeyInput(bus, KEY_TOPIC, t.monotonic))
        home = driver.ik.home().q
        driver.move_joints(home)
        driver.wait_motion()
        q = driver.joint_positions()
        assert max(abs(q[n] - home[n]) for n in home) < 0.005
        driver.close()


def test_no_robot_is_one_line_and_exit_2(master):
    _, env = master
    code, payload, errors = finish(typist_cli(f"http://localhost:{free_port()}", env, "type", "hi", "--keyboard", "E"))
    assert code == 2 and len(errors) == 1 and "no ROS master at" in errors[0]
    assert payload == {"error": errors[0][len("error: "):]}


def fault(uri, words: str) -> None:
    from typist.drivers.ros.bus import RospyBus
    bus = RospyBus(uri)
    try:
        bus.publish(FAULT_TOPIC, "std_msgs/String", {"data": words}, wait=True)
        time.sleep(0.5)         # rospy sends from its own thread: closing at once can drop the message
    finally:
        bus.close()


def type_until(uri, env, text, when, action):
    """Type `text`, do `action` once `when(keys pressed so far)` holds; returns the CLI's result and
    the text the emulator's keyboard reports having typed (its key events through an editor)."""
    from typist.drivers.base import KeyEvent
    from typist.drivers.ros.bus import RospyBus
    from typist.editor import Editor
    from typist.keyboard import builtin_keyboard
    kb = builtin_keyboard("E")
    by_name = {k.name: k for k in kb.keys}
    editor = Editor(kb)
    bus = RospyBus(uri)
    events = []
    bus.subscribe(KEY_TOPIC, "std_msgs/String", lambda m: events.append(json.loads(m["data"])))
    try:
        proc = typist_cli(uri, env, "type", text, "--keyboard", "E", "--no-camera-calibration")
        while proc.poll() is None and not when(sum(e["down"] for e in events)):
            time.sleep(0.05)
        action()
        result = finish(proc)
        time.sleep(0.5)
    finally:
        bus.close()
    editor.feed([KeyEvent(by_name[e["name"]].index, e["name"], e["down"], i) for i, e in enumerate(events)])
    return (*result, editor.text)


@pytest.mark.parametrize("kind", ["killed", "stall", "stuck"])
def test_faults_mid_text_are_one_line_with_the_transcript_kept(master, emulator, kind):
    """The robot's ROS graph dies, its joint states stall, or a joint stops following its goal, while
    typing: one line, exit 1, the arms stopped, and `typed` is exactly what the keyboard sent."""
    uri, env = master
    emu = emulator()
    text = "abcdefghijklmnopqrstuvwxyz " * 4
    actions = {"killed": emu.stop, "stall": lambda: fault(uri, "stall"), "stuck": lambda: fault(uri, "stuck l_arm_el_y")}
    code, run, errors, received = type_until(uri, env, text, lambda presses: presses >= 20, actions[kind])
    if kind == "stuck" and code == 0:       # stuck where the keys it still needed were in reach: typed on
        assert run["exact"] and run["typed"] == received == text, run    # (the feedback aims around it)
        return
    assert code == 1 and len(errors) <= 1, (code, errors, run)
    assert run is not None and not run["exact"] and "stopped" in run, run
    print(kind, "->", run["stopped"], "| typed", repr(run["typed"]))
    if kind != "killed":            # (a killed robot's last events may not have reached this listener)
        assert run["typed"] == received
    if kind == "killed":            # its simulated clock stops with it (the real robot's is the wall clock:
        # there, its joint states stopping is what the driver sees)
        assert ("clock" in run["stopped"] or "joint states stopped" in run["stopped"]) \
            and "motion stopped" in run["stopped"]
    if kind == "stall":
        assert "joint states stopped" in run["stopped"] and "motion stopped" in run["stopped"]
    if kind == "stuck":     # seen as the joint off its goal, or (stuck near where the next keys need it,
        # under the settle tolerance) as presses that keep landing wrong, or (stuck mid-press: the arm
        # lowers the finger) as a finger that cannot lift
        assert ("l_arm_el_y" in run["stopped"] and "motion stopped" in run["stopped"]) or "gave up" in run["stopped"] \
            or "did not retract" in run["stopped"]


def test_another_scenes_calibration_is_found_stale_and_measured_again(master, emulator, tmp_path):
    """The real robot's calibration file is one per robot ("thormang3"), so the emulator's scenes share
    it: a scene whose camera is mounted otherwise (here: as drawn) checks the stored calibration, finds it off and
    calibrates again (what a knocked camera on the real robot gets)."""
    uri, env = master
    emu = emulator(seed=5, randomize=True)          # its camera mounted off, as seed 5 draws it
    code, first, errors = finish(typist_cli(uri, env, "camera", home=tmp_path))
    assert code == 0, (first, errors)
    emu.stop()
    emulator(seed=3)
    proc = typist_cli(uri, env, "calibrate", "--keyboard", "E", "--policy", "scripted", home=tmp_path)
    out, err = proc.communicate(timeout=600)
    cal = json.loads(out.strip().splitlines()[-1])
    assert proc.returncode == 0 and cal["success_after_retries"], (cal, err)
    assert cal["camera"]["stored"] == "stale" and cal["camera"]["checked_px"] > 3.0, cal["camera"]
    assert "stored calibration no longer fits" in err



def test_ctrl_c_mid_text_lifts_the_arms_hands_the_joints_back_and_reports_what_was_typed(master, emulator):
    """Ctrl-C to `typist type --robot thormang3` while it types: exit 130, the report says so with the
    text the keyboard received, and the robot is left as the framework expects it: every joint back
    with its module (none left to typist's streaming, "none"), the arms at rest."""
    from typist.drivers.base import KeyEvent
    from typist.drivers.ros.bus import RospyBus
    from typist.editor import Editor
    from typist.keyboard import builtin_keyboard
    uri, env = master
    emulator()
    kb = builtin_keyboard("E")
    by_name = {k.name: k for k in kb.keys}
    bus = RospyBus(uri)
    events, present = [], {}
    bus.subscribe(KEY_TOPIC, "std_msgs/String", lambda m: events.append(json.loads(m["data"])))
    bus.subscribe("/robotis/present_joint_states", "sensor_msgs/JointState",
                  lambda m: present.update(zip(m["name"], m["position"])))
    text = "the quick brown fox jumps over the lazy dog " * 4
    try:
        proc = typist_cli(uri, env, "type", text, "--keyboard", "E", "--no-camera-calibration")
        while proc.poll() is None and sum(e["down"] for e in events) < 12:     # (4 of them calibration's)
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        code, run, errors = finish(proc)
        time.sleep(0.5)
        owners = bus.call("/robotis/get_present_joint_ctrl_modules", "robotis_controller_msgs/GetJointModule",
                          {"joint_name": sorted(present)})
        before = dict(present)
        time.sleep(0.5)
    finally:
        bus.close()
    editor = Editor(kb)
    editor.feed([KeyEvent(by_name[e["name"]].index, e["name"], e["down"], i) for i, e in enumerate(events)])
    assert code == 130 and run["stopped"] == "interrupted by SIGINT" and run["arms"] == "home", (code, run, errors)
    assert run["typed"] == editor.text and text.startswith(run["typed"]) and run["typed"], (run["typed"], editor.text)
    assert "none" not in owners["module_name"] and set(owners["module_name"]) <= {"base_module", "head_control_module"}
    assert max(abs(present[n] - before[n]) for n in before) < 1e-3       # at rest
