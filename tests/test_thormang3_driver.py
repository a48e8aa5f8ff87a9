"""The real-robot driver's own logic on a test double of the bus (no ROS here; tests/test_ros_e2e.py runs
it over real ROS 1 against the framework emulator): the framework's start-up, what it streams, how it
reads the robot back and watches it, and a press that stops at the keystroke."""
import base64

import math

import numpy as np
import pytest

from typist.drivers.base import SafetyError
from typist.drivers.thormang3 import Thormang3Driver, decode_image
from typist.emulator.framework import INI_POSE_DEG
from typist.keyboard import builtin_keyboard
from typist.kinematics import DualArmIK
from typist.motion import move_tips_and_wait, press_once
from typist.robot_model import load_robot

MODEL = load_robot()
# The framework's ini_pose for the arms (thormang3_base_module/data/ini_pose.yaml): hanging along the body.
HANGING = {n: math.radians(d) for n, d in INI_POSE_DEG.items() if n in MODEL.arm_joints}


class FakeRobot:
    """A bus whose robot follows every joint command exactly, one tick later, on a virtual clock;
    and a keyboard whose 'g' key registers once the left fingertip is 2 mm below its top."""

    def __init__(self, key_top_z, arms=None):
        self.t = 0.0
        self.subs = {}
        self.published = []
        self.ik = DualArmIK(MODEL)
        self.q = dict(self.ik.home().q) | dict(arms or {}) | {"head_y": 0.0, "head_p": 1.12}
        self.key_top_z, self.key_down, self.pending = key_top_z, False, []
        self.modules = {n: "none" for n in self.q}
        self.calls = []
        self.frozen = False         # a robot whose joints stop following
        self.floor_z = None         # a surface the left fingertip cannot go below (the arm stops there)

    # RosBus
    def publish(self, topic, msg_type, msg, wait=False):
        self.published.append((topic, msg))
        if topic == "/robotis/set_joint_states":
            if not self.frozen:
                goal = self.q | {n: v for n, v in zip(msg["name"], msg["position"]) if self.modules.get(n) == "none"}
                tip = self.ik.tip_positions({n: goal[n] for n in MODEL.arm_joints})["left"]
                if self.floor_z is None or tip[2] >= self.floor_z:
                    self.q = goal
            self._scan()
            self._send_state()
        elif topic == "/robotis/base/ini_pose":
            self.modules = {n: "base_module" for n in self.q}
            self.q.update(HANGING)
            self.subs["/robotis/movement_done"]({"data": "base_init"})
        elif topic == "/robotis/head_control/set_joint_states":
            self.q.update(zip(msg["name"], msg["position"]))
            self.subs["/robotis/movement_done"]({"data": "head_control"})

    def subscribe(self, topic, msg_type, cb):
        self.subs[topic] = cb
        if topic == "/robotis/present_joint_states":
            self._send_state()

    def call(self, service, srv_type, req):
        self.calls.append((service, req))
        if service == "/robotis/set_present_joint_ctrl_modules":
            self.modules.update(zip(req["joint_name"], req["module_name"]))
            return {"result": True}
        return {"joint_name": req["joint_name"], "module_name": [self.modules[j] for j in req["joint_name"]]}

    def close(self):
        pass

    def _send_state(self):
        cb = self.subs.get("/robotis/present_joint_states")
        if cb:
            cb({"name": list(self.q), "position": list(self.q.values())})

    # KeyInput
    def _scan(self):
        tip = self.ik.tip_positions({n: self.q[n] for n in MODEL.arm_joints})["left"]
        down = tip[2] <= self.key_top_z - 0.002
        if down != self.key_down:
            self.key_down = down
            self.pending.append(("g", down, self.t))

    def poll(self):
        out, self.pending = self.pending, []
        return out

    # clock
    def clock(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


@pytest.fixture
def robot():
    fake = FakeRobot(key_top_z=-1.0)     # no key under the fingers until a test puts one there
    driver = Thormang3Driver(fake, builtin_keyboard("A"), fake, MODEL, sleep=fake.sleep, clock=fake.clock)
    return fake, driver


def test_connect_runs_the_frameworks_start_up_and_never_asks_for_direct_control():
    fake = FakeRobot(key_top_z=-1.0, arms=HANGING)      # as the robot's own start-up leaves it
    driver = Thormang3Driver(fake, builtin_keyboard("A"), fake, MODEL, sleep=fake.sleep, clock=fake.clock)
    assert driver.ran_ini_pose
    topics = [t for t, _ in fake.published]
    assert ("/robotis/set_control_mode", {"data": "MotionModuleMode"}) in fake.published
    assert not any(m.get("data") == "DirectControlMode" for _, m in fake.published)
    assert topics.index("/robotis/base/ini_pose") < topics.index("/robotis/head_control/set_joint_states")
    assert fake.q["head_p"] == pytest.approx(MODEL.head_pose["head_p"])
    assert all(fake.modules[n] == "none" for n in MODEL.arm_joints)
    assert fake.modules["head_p"] == "head_control_module"
    q = driver.joint_positions()
    assert all(q[n] == pytest.approx(fake.q[n]) for n in MODEL.arm_joints)
    driver.close()
    assert all(fake.modules[n] == "base_module" for n in MODEL.arm_joints)     # handed back


def test_connect_leaves_ini_pose_out_when_a_hand_is_over_the_table(robot):
    """ini_pose lowers the arms along the body, through the table and the keyboard on it: with the
    hands over the table (where the last run left them) connecting leaves it out, and the arms stay."""
    fake, driver = robot                 # the fake robot starts at home, 14 cm over the table
    assert not driver.ran_ini_pose
    assert not any(topic == "/robotis/base/ini_pose" for topic, _ in fake.published)
    assert ("/robotis/set_control_mode", {"data": "MotionModuleMode"}) in fake.published
    assert all(fake.modules[n] == "none" for n in MODEL.arm_joints)
    home = driver.ik.home().q
    assert all(fake.q[n] == pytest.approx(home[n]) for n in MODEL.arm_joints)


def test_a_joint_that_does_not_follow_stops_the_motion(robot):
    from typist.drivers.base import DriverError
    fake, driver = robot
    fake.frozen = True
    driver.move_joints({"l_arm_el_y": fake.q["l_arm_el_y"] - 0.5})
    with pytest.raises(DriverError, match="l_arm_el_y .*motion stopped"):
        driver.wait_motion()
    with pytest.raises(DriverError, match="stopped after a fault"):
        driver.advance(0.05)


def test_stale_joint_states_stop_the_motion(robot):
    from typist.drivers.base import DriverError
    fake, driver = robot
    fake._send_state = lambda: None        # the robot goes quiet
    driver.move_joints({"l_arm_el_y": fake.q["l_arm_el_y"] - 0.2})
    with pytest.raises(DriverError, match="joint states stopped"):
        driver.wait_motion()


def test_a_stop_mid_press_lifts_the_finger_and_keeps_the_keystroke(robot):
    """The joint states stop while the finger is on its key: the last goal sent is the arm's rest point
    above the key (not the stale, pressed-down present), and the keystroke polled before stays in the
    driver's log of what the keyboard sent."""
    from typist.drivers.base import DriverError
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.010
    driver.press("left")
    while not driver.keystrokes():
        driver.advance(driver.control_dt)
    q_rest = {n: driver._q_cmd[n] for n in MODEL.arms["left"].joints}
    fake._send_state = lambda: None         # the robot goes quiet with the key held down
    with pytest.raises(DriverError, match="joint states stopped"):
        driver.advance(0.5)
    last = dict(zip(*[fake.published[-1][1][k] for k in ("name", "position")]))
    assert all(last[n] == pytest.approx(q_rest[n]) for n in q_rest)
    assert [(e.name, e.down) for e in driver.key_log] == [("g", True)]


def test_a_held_press_is_not_a_joint_off_its_goal(robot):
    """Shift held by the left arm while the right arm moves: arrival is judged against the goals sent
    (the left arm's pressed-down pose), not against its rest point above the key; a stiff arm holds
    the key just past where it registered."""
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.010
    result = press_once(driver, "left", actuation_m=0.002, hold=True)
    assert result.event is not None
    driver.move_joints({"r_arm_el_y": fake.q["r_arm_el_y"] - 0.1})
    driver.wait_motion()                    # no "did not reach its goal" for the holding arm
    # ... and the held key is held just past where it registered, not pushed on to the stroke's end
    assert result.extension < driver.press_extension("left") <= result.extension + 0.0015 + 1e-6


def test_motion_streams_speed_limited_joint_states(robot):
    fake, driver = robot
    target = {"l_arm_el_y": fake.q["l_arm_el_y"] - 0.5}
    duration = driver.move_joints(target)
    fake.published.clear()
    driver.wait_motion()
    stream = [m for t, m in fake.published if t == "/robotis/set_joint_states"]
    el = [dict(zip(m["name"], m["position"]))["l_arm_el_y"] for m in stream]
    assert el[-1] == pytest.approx(target["l_arm_el_y"])
    assert max(np.abs(np.diff(el))) / driver.control_dt <= MODEL.velocity_limit * 1.001
    assert len(stream) * driver.control_dt == pytest.approx(duration, abs=3 * driver.control_dt)


def test_a_press_descends_until_the_keystroke_and_returns(robot):
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.010            # the key top 10 mm under the hovering fingertip
    result = press_once(driver, "left", actuation_m=0.002)
    assert result.event is not None and result.event.name == "g" and result.event.down
    assert result.extension == pytest.approx(0.012, abs=0.003)
    assert result.tip[2] == pytest.approx(fake.key_top_z - 0.002, abs=0.003)
    driver.advance(0.2)
    assert driver.press_extension("left") == pytest.approx(0.0)
    assert np.allclose(driver.tip_positions(pressing=True)["left"], rest, atol=2e-4)


def test_a_press_from_the_edge_of_reach_turns_the_torso_with_its_descent(robot):
    """The stock arm presses by lowering itself (IK), the torso held. From a hover at the edge of what
    the arm reaches that way (the left finger across the split, as for 'h' after 't') the descent was
    out of reach 1.6 mm down and typing stopped ("cannot reach ... off by 0.2 mm"); the press now turns
    the torso with it, and the other fingertip stays where it was."""
    fake, driver = robot
    xy, q0 = (0.318, -0.0405), dict(driver._q_cmd)

    def reaches(z):
        return driver.ik.converged(driver.ik.solve({"left": np.array([*xy, z])}, q0, lock_torso=True))
    low, high = -0.14, -0.07            # (out of reach, in reach) with the torso as it stands
    assert not reaches(low) and reaches(high)
    for _ in range(12):
        mid = (low + high) / 2
        low, high = (low, mid) if reaches(mid) else (mid, high)
    move_tips_and_wait(driver, {"left": np.array([*xy, high + 0.0005])}, lock_torso=True)
    torso, right = driver._q_cmd[MODEL.torso_joint], driver.tip_positions()["right"]
    fake.key_top_z = high - 0.003               # a key 3.5 mm under the finger: a 5.5 mm descent
    result = press_once(driver, "left", actuation_m=0.002)
    assert result.event is not None and result.event.down
    assert result.tip[2] == pytest.approx(fake.key_top_z - 0.002, abs=0.002)
    turned = [q[MODEL.torso_joint] for t, m in fake.published if t == "/robotis/set_joint_states"
              for q in [dict(zip(m["name"], m["position"]))]]
    assert max(abs(v - torso) for v in turned) > 1e-3           # the torso turned during the press ...
    assert np.allclose(driver.tip_positions()["right"], right, atol=3e-4)      # ... the right tip held
    driver.advance(0.3)
    assert driver.press_extension("left") == pytest.approx(0.0)
    assert driver._q_cmd[MODEL.torso_joint] == pytest.approx(torso)             # and back as it was


def test_a_reference_key_standing_higher_than_told_ends_its_press_where_it_registers(robot):
    """The stock arm cannot touch the table, so a keyboard standing higher than the set-up table height
    says registers its key early. A press ignores a key-down before 5 mm of descent (a late report of
    an earlier press), and pushed on into the keyboard; the key it was sent to press, which no other
    finger presses (a reference key), counts from 1 mm."""
    fake, driver = robot
    g = builtin_keyboard("A").find("g").index
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.001            # the key registers 3 mm down, not 12
    early = press_once(driver, "left", actuation_m=0.002)
    assert early.event is None and early.extension == 0.0 and [e.name for e in early.other_events][:1] == ["g"]
    driver.advance(0.3)
    result = press_once(driver, "left", actuation_m=0.002, expected=g)
    assert result.event is not None and result.event.name == "g"
    assert result.extension == pytest.approx(0.003, abs=0.0015)


def test_a_press_that_meets_no_key_stops_deepening_where_the_finger_is_blocked(robot):
    """No force sensor: a finger on the case, a gap between keys or the table stops moving while its
    descent goes on being commanded. It pushed on to the 25 mm stroke's end (the servos' position error,
    and so the force, growing all the way); the press now stops deepening within BLOCKED_M of where the
    encoders put the finger, and ends as a stall."""
    from typist.drivers.thormang3 import BLOCKED_M
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.floor_z = rest[2] - 0.006                 # something hard 6 mm under the hovering fingertip
    n0 = len(fake.published)
    result = press_once(driver, "left", actuation_m=0.002)
    assert result.event is None and result.stall_tip is not None
    assert result.stall_tip[2] == pytest.approx(fake.floor_z, abs=0.001)
    commanded = [driver.ik.tip_positions({n: q.get(n, driver._q_cmd[n]) for n in MODEL.arm_joints})["left"][2]
                 for t, m in fake.published[n0:] if t == "/robotis/set_joint_states"
                 for q in [dict(zip(m["name"], m["position"]))]]
    assert fake.floor_z - min(commanded) <= BLOCKED_M + 0.001      # never pushed further than that past it
    fake.floor_z = None
    driver.advance(0.5)
    assert driver.press_extension("left") == pytest.approx(0.0)


def test_calibration_finds_the_table_by_touch_on_the_real_driver(robot):
    """The stalled press above is contact sensing enough to touch the table, as the simulator does:
    until stop 45 the real driver trusted robot.yaml's height, and a table 12 mm higher failed
    calibration (the fingers hovered inside the keys)."""
    from typist.calibrate import measure_table
    fake, driver = robot
    assert driver.senses_contact
    fake.floor_z = MODEL.table_z + 0.012            # under the left fingertip, wherever it goes
    assert measure_table(driver) == pytest.approx(fake.floor_z, abs=0.002)


def test_a_dry_run_floor_holds_on_the_real_driver(robot):
    """The real robot's dry run: a move to a target under the floor ends on it (a rehearsal goes on),
    a press stops at it, and the key 10 mm under the fingertip never registers."""
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.010
    driver.floor_z = fake.key_top_z + 0.005
    move_tips_and_wait(driver, {"left": rest - np.array([0.0, 0.0, 0.020])})
    assert driver.tip_positions()["left"][2] == pytest.approx(driver.floor_z, abs=3e-4)
    result = press_once(driver, "left", actuation_m=0.002)
    assert result.event is None and not fake.key_down
    assert driver.tip_positions(pressing=True)["left"][2] >= driver.floor_z - 1e-4


def test_keyboard_reports_name_the_key_that_went_down(robot):
    # Keyboard A has two Shifts, two Enters and two each of '5', '-', '/': every report must name the
    # key that moved (one name-to-key map had the left Shift's and the main '5', '-', '/' and Enter's
    # reports name the right Shift and the keypad's keys, so a press on them read as a wrong key).
    fake, driver = robot
    kb = builtin_keyboard("A")
    left_shift, right_shift = kb.named("shift")
    fake.pending = [("KEY_LEFTSHIFT", True, 0.0), ("KEY_5", True, 0.1), ("KEY_KP5", True, 0.2),
                    ("KEY_ENTER", True, 0.3), ("KEY_KPENTER", True, 0.4), ("KEY_CAPSLOCK", True, 0.5),
                    ("KEY_RIGHTSHIFT", True, 0.6), ("KEY_F13", True, 0.7), ("#42", True, 0.8), ("g", True, 0.9)]
    got = [e.key_index for e in driver.keystrokes()]
    main_5, pad_5 = sorted(kb.named("5"), key=kb.main_distance)
    main_enter, pad_enter = sorted(kb.named("enter"), key=kb.main_distance)
    assert got == [left_shift.index, main_5.index, pad_5.index, main_enter.index, pad_enter.index,
                   kb.find("caps lock").index, right_shift.index, 42, kb.find("g").index]
    assert pad_5.center[0] > 100 and left_shift.center[0] < right_shift.center[0]


def test_the_keyboards_caps_lock_light_tells_the_computers_caps_lock(robot):
    """Keystrokes cannot tell whether the computer's Caps Lock was on before typing began (the editor
    took it as off: 'hello' would have come out 'HELLO' and been judged exact); the keyboard's LED can."""
    from types import SimpleNamespace

    from typist.drivers.thormang3 import EvdevKeyInput
    fake, driver = robot
    assert driver.caps_lock_on() is None            # a key input that cannot tell
    fake.caps_lock = lambda: True
    assert driver.caps_lock_on() is True
    keys = EvdevKeyInput.__new__(EvdevKeyInput)
    keys._evdev = SimpleNamespace(ecodes=SimpleNamespace(LED_CAPSL=1, EV_LED=17))
    with_leds = {17: [0, 1, 2]}                                   # Num, Caps and Scroll Lock LEDs
    keys.device = SimpleNamespace(leds=lambda: [0, 1], capabilities=lambda: with_leds)   # Num and Caps lit
    assert keys.caps_lock() is True
    keys.device = SimpleNamespace(leds=lambda: [0], capabilities=lambda: with_leds)
    assert keys.caps_lock() is False
    # A keyboard with no Caps Lock LED cannot tell (its light is never lit): not "off".
    keys.device = SimpleNamespace(leds=lambda: [], capabilities=lambda: {1: [30, 38]})
    assert keys.caps_lock() is None

    def unplugged():
        raise OSError(19, "No such device")
    keys.device = SimpleNamespace(leds=unplugged, capabilities=lambda: with_leds)
    assert keys.caps_lock() is None


def test_out_of_limit_targets_publish_nothing(robot):
    fake, driver = robot
    fake.published.clear()
    with pytest.raises(SafetyError):
        driver.move_joints({"r_arm_el_y": 3.0})
    driver.advance(0.05)
    moved = [dict(zip(m["name"], m["position"]))["r_arm_el_y"] for t, m in fake.published
             if t == "/robotis/set_joint_states"]
    assert all(v == pytest.approx(fake.q["r_arm_el_y"]) for v in moved)


def test_camera_images_decode():
    rgb = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    msg = {"height": 4, "width": 5, "encoding": "rgb8", "step": 15, "data": base64.b64encode(rgb.tobytes()).decode()}
    assert np.array_equal(decode_image(msg), rgb)
    bgr = dict(msg, encoding="bgr8")
    assert np.array_equal(decode_image(bgr), rgb[:, :, ::-1])
    alpha = np.full((4, 5, 1), 255, np.uint8)
    for enc, pixels in (("rgba8", rgb), ("bgra8", rgb[:, :, ::-1])):      # (cameras that send an alpha byte)
        four = np.concatenate([pixels, alpha], axis=2)
        padded = np.concatenate([four.reshape(4, 20), np.zeros((4, 4), np.uint8)], axis=1)   # a row step of 24
        msg4 = {"height": 4, "width": 5, "encoding": enc, "step": 24, "data": padded.tobytes()}
        assert np.array_equal(decode_image(msg4), rgb), enc
    with pytest.raises(Exception, match="not supported"):
        decode_image(dict(msg, encoding="yuv422"))


def test_a_press_goes_faster_in_the_air_and_meets_the_key_at_the_press_speed(robot):
    """The part of a press above where any key top can be (in_air_m) and the way back up are covered
    faster than the press speed; a key is only ever met at the press speed; every change of speed is
    within the air's acceleration (the press used to start, stop and turn with a step of the press
    speed in one tick: 2.5-2.9 times the joints' acceleration limits). A press over a key 6 mm down,
    told 4 mm of it is air, registers sooner than one told nothing."""
    from typist.drivers.thormang3 import AIR_ACCEL_M_S2, AIR_SPEED_M_S, CONTROL_DT, PRESS_SPEED_M_S
    fake, driver = robot
    rest = driver.tip_positions()["left"]
    fake.key_top_z = rest[2] - 0.006
    took, ticks, sent = {}, {}, {}
    for in_air in (0.0, 0.004):
        depths = []
        fake.published.clear()
        start = driver.time()
        result = press_once(driver, "left", actuation_m=0.002, in_air_m=in_air,
                            each_tick=lambda: depths.append(driver._press["left"].depth))
        took[in_air] = result.event.time - start
        while driver._press["left"].depth > 0:
            driver.advance(CONTROL_DT)
            depths.append(driver._press["left"].depth)
        ticks[in_air] = np.diff([0.0] + depths) / CONTROL_DT       # commanded speed per tick, down positive
        sent[in_air] = [dict(zip(m["name"], m["position"])) for t, m in fake.published if t == "/robotis/set_joint_states"]
        driver.advance(0.2)
        assert np.allclose(driver.tip_positions(pressing=True)["left"], rest, atol=2e-4)
    speeds = ticks[0.004]
    assert took[0.004] < took[0.0] - 0.02, took
    ends = np.cumsum(speeds * CONTROL_DT)
    starts = ends - speeds * CONTROL_DT
    past_air = ends - np.maximum(starts, 0.004)          # of each tick's way down, how much below the air
    assert np.all(past_air[speeds > 0] <= PRESS_SPEED_M_S * CONTROL_DT + 1e-9)    # there: the press speed
    assert speeds.max() > 1.5 * PRESS_SPEED_M_S and np.abs(speeds).max() <= AIR_SPEED_M_S + 1e-9
    for in_air in (0.0, 0.004):
        assert -ticks[in_air].min() > 1.5 * PRESS_SPEED_M_S          # back up faster, both presses
        assert np.all(np.abs(np.diff(np.r_[0.0, ticks[in_air], 0.0])) <= AIR_ACCEL_M_S2 * CONTROL_DT + 1e-9)
        joints = [n for n in MODEL.arm_joints if n.startswith("l_")]
        q = np.array([[c[n] for n in joints] for c in sent[in_air]])
        accel = np.abs(np.diff(q, n=2, axis=0)) / CONTROL_DT ** 2
        assert accel.max() <= MODEL.acceleration_limit
    assert ticks[0.0].max() <= PRESS_SPEED_M_S + 1e-9
