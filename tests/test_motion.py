import numpy as np
import pytest

from typist.drivers.base import JointPath, SafetyError
from typist.keyboard import builtin_keyboard


def test_joint_path_respects_speed_and_acceleration_limits():
    vmax, amax, dt = 3.0, 20.0, 1 / 240
    wps = [{"a": 0.0, "b": 0.0}, {"a": 0.4, "b": -0.1}, {"a": 0.9, "b": 0.3}, {"a": 1.0, "b": 0.3}]
    path = JointPath(wps, vmax, amax, t0=0.0)
    ts = np.arange(0, path.duration + dt, dt)
    q = np.array([[path.sample(t)[n] for n in "ab"] for t in ts])
    v = np.diff(q, axis=0) / dt
    assert np.max(np.abs(v)) <= vmax * 1.001
    assert np.allclose(q[-1], [1.0, 0.3]) and np.allclose(q[0], [0.0, 0.0])
    assert path.done(path.duration) and not path.done(path.duration / 2)


def test_a_ticks_sample_is_the_vectorised_paths_to_the_bit():
    """JointPath.sample (one time a tick, in plain floats) gives exactly what its vectorised form,
    which the limit checks sample, gives: on random paths, toppra's and the trapezoid's, at times
    before, on, between and after their grid points."""
    rng = np.random.default_rng(7)
    for n in range(12):
        wps = [dict(zip("abcdefg", row)) for row in np.cumsum(rng.normal(0, 0.05, (int(rng.integers(2, 9)), 7)), axis=0)]
        path = JointPath(wps, 3.0, 20.0, t0=0.25, dt=1 / 240 if n % 2 else None)
        ts = np.concatenate([rng.uniform(-0.1, path.duration + 0.1, 200), path._grid_t, [0.0, path.duration]])
        for t in ts + 0.25:
            vectorised = path._at(float(path._s(t - path.t0)))[0]     # (the sample of before)
            assert np.array_equal(np.array(list(path.sample(t).values())), vectorised), (n, t)


def _saturation(path, names, vmax, amax, dt):
    """Per tick, the largest joint speed or acceleration as a fraction of its limit."""
    ts = np.arange(0, path.duration + dt, dt)
    q = np.array([[path.sample(t)[n] for n in names] for t in ts])
    v = np.diff(q, axis=0) / dt
    return np.maximum(np.abs(v[1:]).max(1) / vmax, np.abs(np.diff(v, axis=0) / dt).max(1) / amax)


def test_joint_path_is_time_optimal_along_its_curve(monkeypatch):
    """At most ticks of a JointPath along a bending path some joint is at its speed or its
    acceleration limit: toppra's time-optimal timing of the path, and never past a limit. The
    trapezoid along the path parameter that it replaced (still the fallback) leaves joints short of
    both where the path bends, and takes longer."""
    import typist.drivers.base as base
    vmax, amax, dt = 3.06, 20.0, 1 / 240
    wps = [{"a": 0.3 * np.sin(t), "b": 0.3 * (1 - np.cos(t)), "c": 0.1 * t} for t in np.linspace(0, np.pi / 2, 12)]
    path = JointPath(wps, vmax, amax, t0=0.0, dt=dt)
    sat = _saturation(path, "abc", vmax, amax, dt)
    assert sat.max() <= 1.0 + 1e-6
    assert np.mean(sat > 0.95) > 0.6, np.mean(sat > 0.95)
    monkeypatch.setattr(base, "_toppra_speeds", lambda *args: None)
    trapezoid = JointPath(wps, vmax, amax, t0=0.0, dt=dt)
    assert np.mean(_saturation(trapezoid, "abc", vmax, amax, dt) > 0.95) < 0.2
    assert path.duration < 0.97 * trapezoid.duration, (path.duration, trapezoid.duration)


def test_targets_outside_joint_limits_or_workspace_are_refused(sim):
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    with pytest.raises(SafetyError, match="outside"):
        driver.move_joints({"l_arm_el_y": 3.0})
    before = driver.joint_positions()
    # Forearm raised: inside the joint limits, but the fingertip would leave the workspace box.
    raised = {j: 0.0 for j in driver.model.arms["left"].joints} | {"l_arm_sh_p1": -1.2}
    tip = driver.ik.tip_positions({**{n: before[n] for n in driver.model.arm_joints}, **raised})["left"]
    assert tip[2] > driver.model.workspace_max[2]
    with pytest.raises(SafetyError, match="workspace"):
        driver.move_joints(raised)
    driver.advance(0.1)
    assert driver.joint_positions()["l_arm_sh_p1"] == pytest.approx(before["l_arm_sh_p1"])


def test_the_head_holds_still_while_the_arms_move(sim):
    """The camera is on the head: a closed-loop policy looks between moves, so the head must not swing
    with the torso (it did, 0.04 rad after six moves, before its servos held it)."""
    import numpy as np

    from typist.keyboard import builtin_keyboard
    from typist.motion import move_tips_and_wait
    driver, _ = sim(builtin_keyboard("D"), seed=3)
    before = driver.joint_positions()
    tips = driver.tip_positions()
    targets = {arm: tips[arm] + np.array([0.12, -0.05 if arm == "left" else 0.05, -0.05]) for arm in tips}
    move_tips_and_wait(driver, targets)
    for _ in range(4):
        targets = {arm: t + np.array([0.002, 0.0, 0.0]) for arm, t in targets.items()}
        move_tips_and_wait(driver, targets)
    after = driver.joint_positions()
    for name in driver.model.head_joints:
        assert abs(after[name] - before[name]) < 1e-6, name


def test_every_tick_keeps_the_hands_apart(sim):
    """Targets are checked before a motion starts, the pose in between only tick by tick: a motion
    bringing the fingertips 30 mm apart is stopped on the tick the gap falls under the limit."""
    from typist.drivers.base import MIN_ARM_GAP_M
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    q = driver.joint_positions()
    close = driver.ik.solve_or_raise({"left": np.array([0.30, 0.015, -0.10]), "right": np.array([0.30, -0.015, -0.10])},
                                     {n: q[n] for n in driver.model.arm_joints}).q
    driver.move_joints(close)
    with pytest.raises(SafetyError, match="apart"):
        driver.wait_motion()
    assert driver.safety.violations == 1 and not driver.moving()
    tips = driver.tip_positions()
    assert np.linalg.norm(tips["left"] - tips["right"]) > MIN_ARM_GAP_M * 0.9     # stopped there, not beyond


def test_a_finger_pushing_over_its_cap_is_stopped_and_released(sim, monkeypatch):
    driver, _ = sim(builtin_keyboard("E"), seed=0)
    driver.advance(0.05)
    assert driver.safety.summary()["peak_finger_force"] <= 1.0
    monkeypatch.setattr(driver, "_hw_finger_forces", lambda: {"left": 0.1, "right": driver.model.press_force * 1.5})
    with pytest.raises(SafetyError, match="right finger pushed"):
        driver.advance(0.05)
    assert driver.safety.violations == 1


def test_a_commanded_fingertip_outside_the_workspace_counts_as_a_violation():
    from typist.drivers.base import SafetyMonitor
    monitor = SafetyMonitor(3.0, 20.0, 1 / 240, (np.array([0.05, -0.55, -0.3]), np.array([0.6, 0.55, 0.3])))
    hands = {"left": np.array([[0.3, 0.2, 0.0]]), "right": np.array([[0.3, -0.2, 0.0]])}
    monitor.check_pose({"left": np.array([0.3, 0.2, 0.0]), "right": np.array([0.3, -0.2, 0.0])}, hands)
    with pytest.raises(SafetyError, match="outside the workspace"):
        monitor.check_pose({"left": np.array([0.3, 0.2, 0.31]), "right": np.array([0.3, -0.2, 0.0])}, hands)
    assert monitor.summary()["violations"] == 1 and monitor.summary()["min_arm_gap_mm"] == 400.0


def test_a_motion_may_begin_outside_the_box_and_come_in_but_never_go_further_out():
    """The real robot starts in the framework's ini_pose, its hands below the workspace box: the first
    motion (home) must be allowed to bring them in; once inside, leaving again is a violation."""
    from typist.drivers.base import SafetyMonitor
    monitor = SafetyMonitor(3.0, 20.0, 1 / 240, (np.array([0.05, -0.55, -0.3]), np.array([0.6, 0.55, 0.3])))
    right = np.array([0.3, -0.2, 0.0])
    hands = lambda left: {"left": left[None], "right": right[None]}
    low = np.array([0.16, 0.3, -0.31])
    monitor.begin_pose({"left": low, "right": right}, hands(low))
    for z in (-0.31, -0.305, -0.2):
        tip = np.array([0.16, 0.3, z])
        monitor.check_pose({"left": tip, "right": right}, hands(tip))
    with pytest.raises(SafetyError, match="outside the workspace"):
        monitor.check_pose({"left": low, "right": right}, hands(low))
    monitor.begin_pose({"left": low, "right": right}, hands(low))
    lower = np.array([0.16, 0.3, -0.32])
    with pytest.raises(SafetyError, match="outside the workspace"):       # further out than it began
        monitor.check_pose({"left": lower, "right": right}, hands(lower))


# Both arms as typing had them on keyboard A (seed 0, randomised scene) after calibration, and after
# its first 'T': the left shoulder roll then 0.057 rad short of its limit (1.571).
CALIBRATED = {"torso_y": -0.0489, "l_arm_sh_p1": -0.7468, "l_arm_sh_r": 1.1695, "l_arm_sh_p2": 1.4038,
              "l_arm_el_y": -0.1019, "l_arm_wr_r": 0.8539, "l_arm_wr_y": 0.4359, "l_arm_wr_p": -1.3056,
              "r_arm_sh_p1": 0.7605, "r_arm_sh_r": -1.0857, "r_arm_sh_p2": -1.3914, "r_arm_el_y": 0.0919,
              "r_arm_wr_r": -0.8344, "r_arm_wr_y": -0.4569, "r_arm_wr_p": 1.2682}
NEAR_A_LIMIT = {"torso_y": -0.0489, "l_arm_sh_p1": -0.7841, "l_arm_sh_r": 1.5141, "l_arm_sh_p2": 1.3965,
                "l_arm_el_y": -0.4952, "l_arm_wr_r": 0.8458, "l_arm_wr_y": 0.3201, "l_arm_wr_p": -1.2901,
                "r_arm_sh_p1": 0.6971, "r_arm_sh_r": -0.7965, "r_arm_sh_p2": -1.345, "r_arm_el_y": -0.0662,
                "r_arm_wr_r": -0.8483, "r_arm_wr_y": -0.4876, "r_arm_wr_p": 1.1737}


def _along(driver, path, arm):
    """The fingertip at every control tick of `path` timed as the driver times it, from where it is."""
    from typist.drivers.base import JointPath
    q = driver.joint_positions()
    m = driver.model
    timed = JointPath([{n: q[n] for n in path[-1]}] + path, m.velocity_limit, m.acceleration_limit, 0.0,
                      driver.control_dt)
    pose = {n: q[n] for n in m.arm_joints}
    tips = [driver.ik.tip_positions({**pose, **timed.sample(t)})[arm]
            for t in np.arange(0.0, timed.duration + driver.control_dt, driver.control_dt)]
    return timed.duration, np.array(tips)


def test_typing_moves_the_quick_way_where_the_straight_line_drifts_into_a_joint_limit(sim):
    """The move from 'T' to 'H' along a straight fingertip line (IK every 4 mm from the last solution)
    runs the shoulder roll into its limit and the wrist turns fast for it: twice its largest joint
    change's time. Typing's path (Typewriter._plan) takes a straight line in joint space to the pose
    solved from where typing started instead, within 10% of that joint's time, its fingertip never
    more than a millimetre below the straight line nor 5 mm beside it; and a joint line whose tip
    would sag further is refused."""
    from typist.drivers.base import rest_to_rest
    from typist.keyframe import KeyFrame
    from typist.motion import joint_line, plan_tips
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("A")
    driver, _ = sim(kb, seed=0)
    driver.jump_to(CALIBRATED)
    writer = Typewriter(driver, kb, KeyFrame(0.0, 0.0, 0.0, -0.153))   # typing starts from here
    driver.jump_to(NEAR_A_LIMIT)
    start = driver.tip_positions()["left"]
    goal = start + np.array([-0.0184, -0.0243, 0.0])
    writer.tips = dict(driver.tip_positions())
    m = driver.model
    straight, _ = _along(driver, plan_tips(driver, {"left": goal}, lock_torso=True), "left")
    path = writer._plan("left", goal)
    took, tips = _along(driver, path, "left")
    change = max(abs(path[-1][n] - NEAR_A_LIMIT[n]) for n in path[-1])
    shortest = rest_to_rest(change, m.velocity_limit, m.acceleration_limit)
    assert straight > 1.8 * shortest, (straight, shortest)      # the drift this is about
    assert took < 1.1 * shortest, (took, shortest)
    line = start + np.linspace(0, 1, len(tips))[:, None] * (goal - start)
    assert tips[:, 2].min() > start[2] - 0.0011
    assert np.linalg.norm(tips[:, :2] - line[:, :2], axis=1).max() < 0.006     # (ticks vs. fractions of the way)
    assert np.linalg.norm(tips[-1] - goal) < 5e-4
    # The same line claimed to end 5 mm higher than its pose puts the tip: the tip sags under it.
    pose = {**NEAR_A_LIMIT, **path[-1]}
    assert joint_line(driver, "left", pose, goal + np.array([0.0, 0.0, 0.005])) is None
    assert joint_line(driver, "left", pose, goal) is not None


def test_a_press_reports_what_the_keyboard_said_in_the_order_it_happened():
    """The space bar pressed by the arms in turns: the press's own key-down came before the key-up of
    the other finger's keystroke in its events, and the typewriter took the bar to be up while it was
    down (the next press met it at its bottom and registered nothing)."""
    from typist.drivers.base import KeyEvent
    from typist.motion import PressResult
    up, down = KeyEvent(94, "space", False, 5.071), KeyEvent(94, "space", True, 5.1)
    later = KeyEvent(3, "x", False, 5.2)
    assert PressResult("left", down, None, 0.0, [up, later]).events == [up, down, later]
    assert PressResult("left", None, None, 0.0, [up, later]).events == [up, later]
