"""Exact typing on every built-in keyboard and on a public KLE preset, checked by the editor."""
from pathlib import Path

import numpy as np
import pytest
from layouts import one_shift_60

from typist.calibrate import calibrate
from typist.drivers.base import KeyEvent
from typist.editor import Editor
from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, load_keyboard
from typist.policies import get_policy
from typist.robot_model import ARMS
from typist.typewriter import CLEARANCE_M, ROW_RISE_M, TypingError, plan_strokes, split_x, type_text

PANGRAM = "The quick brown fox jumps over the lazy dog."
KLE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "kle"


def calibrated(sim, kb, seed):
    driver, truth = sim(kb, seed=seed)
    cal = calibrate(driver, kb, get_policy("scripted"))
    assert cal.success, cal.reason
    editor = Editor(kb)
    editor.feed(cal.events)
    return driver, cal, editor


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_pangram_exact_on_each_builtin(sim, name):
    kb = builtin_keyboard(name)
    driver, cal, editor = calibrated(sim, kb, seed=5)
    report = type_text(driver, kb, cal.frame, PANGRAM, editor)
    assert report.typed == PANGRAM
    assert report.exact and report.sim_seconds > 0
    assert report.wpm > 20


def test_symbols_newline_and_tab_on_a_public_preset(sim):
    path = KLE / "ansi-104.json"
    if not path.exists():
        pytest.skip("shared/reference/kle is not beside this checkout")
    kb = load_keyboard(path)
    driver, cal, editor = calibrated(sim, kb, seed=3)
    text = "a+b={x}\t'q'\n~`!@#$%^&*()_|\\<>?/"
    report = type_text(driver, kb, cal.frame, text, editor)
    assert report.typed == text


def test_characters_the_keyboard_lacks_are_refused_before_moving():
    kb = builtin_keyboard("E")
    with pytest.raises(TypingError, match="cannot type 'é'"):
        plan_strokes(kb, "café")


def test_shift_comes_from_the_other_arm_and_the_split_is_between_a_and_l():
    kb = builtin_keyboard("A")
    mid = split_x(kb)
    assert kb.find("g").center[0] < mid < kb.find("h").center[0]
    for stroke in plan_strokes(kb, "Hello World!"):
        if stroke.shift is not None:
            shift_side = "left" if stroke.shift.center[0] < mid else "right"
            assert shift_side != stroke.arm


def test_a_wrong_key_is_erased_and_retyped_with_the_refined_frame(sim):
    """Shift the calibrated key frame 12 mm along the rows (more than half a key): some presses land
    on a neighbour, which the editor shows; Backspace erases it and the refit frame gets it right."""
    from typist.keyframe import from_reference_presses
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=1)
    # A calibration that went wrong consistently: both reference presses believed 12 mm to the left of
    # where they were, so the frame agrees with its own evidence and only a wrong key can correct it.
    along = cal.frame.to_base([[12.0, 0.0]])[0] - cal.frame.to_base([[0.0, 0.0]])[0]
    (ka, ta), (kl, tl) = [(cal.frame.keys[i], cal.frame.pairs[i][1]) for i in (0, 1)]
    f = from_reference_presses(kb, ka, np.append(ta - along, 0), kl, np.append(tl - along, 0), cal.frame.top_z)
    text = "hello world, typing with a biased frame"
    report = type_text(driver, kb, f, text, editor)
    assert report.typed == text
    assert report.wrong_keystrokes >= 1 and report.corrections >= 1


def test_a_character_that_always_comes_out_wrong_ends_the_run(sim, monkeypatch):
    """Wrong, Backspace, wrong, Backspace, ...: the tries are counted per character across it all, so
    the run stops with what the computer received instead of going on for ever."""
    from typist.drivers.base import KeyEvent
    from typist.typewriter import MAX_TRIES_PER_CHAR, Typewriter, TypingAborted
    kb = builtin_keyboard("E")
    driver, cal, editor = calibrated(sim, kb, seed=2)
    wrong, back = kb.find("q"), kb.find("backspace")
    strokes = []

    def stroke(self, s, strokes_, position):
        key = back if s.key.index == back.index else (wrong if s.char == "x" else s.key)
        strokes.append(key.name)
        t = len(strokes) * 0.1
        self._take([KeyEvent(key.index, key.name, True, t), KeyEvent(key.index, key.name, False, t + 0.05)])
    monkeypatch.setattr(Typewriter, "_stroke", stroke)
    with pytest.raises(TypingAborted, match="tries at character 3") as err:
        Typewriter(driver, kb, cal.frame, editor).type_text("abxd")
    assert err.value.typed in ("ab", "abq")
    assert strokes.count("q") == MAX_TRIES_PER_CHAR


def test_a_stopped_run_comes_back_whole_from_a_worker_process():
    """A run stopped in a worker process (a benchmark's, --jobs) is sent back pickled: it arrives with
    its reason and what it typed. Without both it could not be rebuilt, and the pool broke."""
    import pickle

    from typist.typewriter import TypingAborted
    e = pickle.loads(pickle.dumps(TypingAborted("the 'q' key stays down", "The 7")))
    assert isinstance(e, TypingAborted) and str(e) == "the 'q' key stays down" and e.typed == "The 7"


def test_the_space_bar_goes_to_the_arm_its_neighbours_leave_free():
    kb = builtin_keyboard("A")
    assert [s.arm for s in plan_strokes(kb, "j k")] == ["right", "left", "right"]
    assert [s.arm for s in plan_strokes(kb, "f d")] == ["left", "right", "left"]
    # Its neighbours on both sides: the arm that did not press the character before it.
    assert plan_strokes(kb, "k d")[1].arm == "left"
    # A 1u key stays with its own half whatever its neighbours.
    assert [s.arm for s in plan_strokes(kb, "fgf")] == ["left", "left", "left"]


@pytest.mark.parametrize("name", ["A", "laptop-a"])
def test_the_arms_move_while_the_other_presses_and_never_touch(sim, name):
    """Typing overlaps the arms (one moves while the other presses, and presses while the other's
    finger is still on its way up), and the robot's collision shapes of the two arms stay apart at
    every tick (measured here with PyBullet on the URDF, not with the planner's own hpp-fcl model):
    the planner keeps CLEARANCE_M at its waypoints, a little less may be left between them. The
    hands' safety gap alone (fingertip, finger base, wrist) does not see the forearms."""
    from arm_clearance import ArmClearance

    from typist.motion import CLEAR_M, other
    from typist.robot_model import ARMS
    kb = builtin_keyboard(name)
    driver, cal, editor = calibrated(sim, kb, seed=2)
    clearance, seen = ArmClearance(), {"min": 1.0, "overlapped": 0, "pressed_while_other_rises": 0}
    last, deepest, was = {}, {}, {}

    def watch(d):
        q = d.joint_positions()
        q = {n: q[n] for n in d.model.arm_joints}
        for arm in ARMS:
            moving = any(abs(q[j] - last.get(j, q[j])) > 1e-5 for j in d.model.arms[arm].joints)
            seen["overlapped"] += moving and d.press_extension(other(arm)) > 1e-3
        last.update(q)
        for arm in ARMS:    # a press that starts while the other finger is not yet clear of its key
            ext, o = d.press_extension(arm), other(arm)
            deepest[arm] = max(deepest.get(arm, 0.0), ext) if ext > 2e-4 else 0.0
            if ext > 5e-4 >= was.get(arm, 0.0) and deepest.get(o, 0.0) > 0.0:
                clear_at = deepest[o] - kb.actuation_mm / 1000 - CLEAR_M     # as motion.press_once has it
                seen["pressed_while_other_rises"] += d.press_extension(o) > clear_at + 1e-3
            was[arm] = ext
        seen["min"] = min(seen["min"], clearance.distance(q))

    driver.add_tick_hook(watch)
    report = type_text(driver, kb, cal.frame, PANGRAM, editor)
    assert report.exact
    assert seen["overlapped"] > 50
    assert seen["pressed_while_other_rises"] >= 4    # one or none when each press waited for the last
    assert seen["min"] > CLEARANCE_M - 0.002, f"the arms came {seen['min'] * 1000:.1f} mm apart"


def test_a_lagging_arm_widens_the_time_slack_and_the_arms_still_never_touch(sim):
    """An arm that falls behind its commands (the slow-arm fault: a first-order lag of 0.12 s) is seen
    by its encoders: the time slack the two arms' timed paths are compared with grows by that lag
    (Typewriter._behind), and the arms' collision shapes keep apart at every tick (PyBullet on the
    URDF) while the text comes out exact. Without a lagging arm the slack stays at TIME_SLACK_S."""
    from arm_clearance import ArmClearance

    from typist.drivers.sim_faults import SimFaults, parse_fault
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=2)
    driver._world.faults = SimFaults(driver._world, [parse_fault("lag:left", kb)], seed=2)
    writer = Typewriter(driver, kb, cal.frame, editor)
    clearance, seen = ArmClearance(), {"min": 1.0, "left": 0.0, "right": 0.0}

    def watch(d):
        q = d.joint_positions()
        seen["min"] = min(seen["min"], clearance.distance({n: q[n] for n in d.model.arm_joints}))
        for arm in ("left", "right"):
            seen[arm] = max(seen[arm], writer._behind(arm))

    driver.add_tick_hook(watch)
    assert writer.type_text(PANGRAM).exact
    assert seen["left"] > 0.05, seen
    assert seen["right"] < 0.03, seen
    assert seen["min"] > CLEARANCE_M - 0.002, f"the arms came {seen['min'] * 1000:.1f} mm apart"


def test_a_press_sets_off_as_its_arm_arrives_and_comes_down_on_its_key(sim, monkeypatch):
    """A press starts in its arm's last millimetres (within EARLY_PRESS_RADIUS_M of where the tip
    comes to rest, by the encoders), so the finger reaches the key tops only once the arm has
    stopped: no sideways travel at or below the key tops' height. Without the early start no press
    would begin while its arm still moves. An arm waiting over its key for the other's press has its
    finger lowered meanwhile, to LANDING_M above where presses found the key tops (its press then
    takes only the last millimetres), starting in that arm's own last millimetres as a press would,
    and never moves with it lowered."""
    from typist.robot_model import ARMS
    from typist.typewriter import EARLY_PRESS_RADIUS_M, TYPING_HOVER_M
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=2)
    ticks, presses = [], []     # per tick: fingertips (encoders, press included), extensions; presses sent
    acts = []                   # (what, arm) for each lowering, press, release and path sent
    lowerings = []              # for each lowering, whether its arm was still moving
    press, move_path, lower, release = driver.press, driver.move_path, driver.lower, driver.release

    def logged_press(arm, *args, **kwargs):
        presses.append((len(ticks), arm, driver.moving(set(driver.model.arms[arm].joints)),
                        driver.press_extension(arm)))
        acts.append(("press", arm))
        return press(arm, *args, **kwargs)

    def logged_move(path, *args, **kwargs):
        for arm in ARMS:
            if set(driver.model.arms[arm].joints) & set(path[-1]):
                acts.append(("move", arm))
        return move_path(path, *args, **kwargs)

    def logged_lower(arm, *args):
        acts.append(("lower", arm))
        lowerings.append(driver.moving(set(driver.model.arms[arm].joints)))
        return lower(arm, *args)

    def logged_release(arm):
        acts.append(("release", arm))
        return release(arm)

    def watch(d):
        tips = d.tip_positions(pressing=True)
        ticks.append(({a: tips[a][:2].copy() for a in ARMS}, {a: d.press_extension(a) for a in ARMS}))

    monkeypatch.setattr(driver, "press", logged_press)
    monkeypatch.setattr(driver, "move_path", logged_move)
    monkeypatch.setattr(driver, "lower", logged_lower)
    monkeypatch.setattr(driver, "release", logged_release)
    driver.add_tick_hook(watch)
    assert type_text(driver, kb, cal.frame, PANGRAM, editor).exact
    worst_start, worst_low, lowered = 0.0, 0.0, []
    for i, arm, _, from_ext in presses:
        ext = np.array([t[1][arm] for t in ticks[i:i + 60]])
        drops = np.flatnonzero(np.diff(ext) < 0)      # actuation: the finger turns back there (a held
        deepest = i + int(drops[0] if len(drops) else np.argmax(ext))    # Shift may rest at its deepest)
        rest = ticks[deepest][0][arm]
        worst_start = max(worst_start, float(np.linalg.norm(ticks[i][0][arm] - rest)))
        worst_low = max([worst_low] + [float(np.linalg.norm(ticks[k][0][arm] - rest)) for k in range(i, deepest + 1)
                                       if ticks[k][1][arm] >= TYPING_HOVER_M - 1e-4])
        if from_ext > 0.5 * TYPING_HOVER_M:     # (a finger rising from a press is this far up before it moves)
            lowered.append((deepest - i) * driver.control_dt)      # press sent -> its key registered
    early = sum(moving for _, _, moving, _ in presses)
    assert len(presses) >= 40
    assert early >= 10, f"{early} of {len(presses)} presses set off before their arm stopped"
    assert worst_start <= EARLY_PRESS_RADIUS_M + 5e-4, worst_start
    assert worst_low < 2e-4, f"the fingertip moved {worst_low * 1000:.2f} mm sideways at the key tops' height"
    full_descent = (TYPING_HOVER_M + kb.actuation_mm / 1000) / driver.model.press_speed
    assert len(lowered) >= 3, f"{len(lowered)} presses from a lowered finger"
    assert max(lowered) < 0.6 * full_descent, (lowered, full_descent)
    after_lowering = [next((what for what, a in acts[i + 1:] if a == arm), None)
                      for i, (what, arm) in enumerate(acts) if what == "lower"]
    assert "move" not in after_lowering, "an arm set off with its finger lowered"
    # (7 of 9 here; none before a finger could come down in its arm's last millimetres)
    assert sum(lowerings) >= 3, f"{sum(lowerings)} of {len(lowerings)} lowerings in the arm's last millimetres"


def test_shift_goes_down_while_the_keys_arm_is_still_on_its_way(sim, monkeypatch):
    """A capital's Shift is pressed as its own arm arrives, not once both arms have stopped: the
    key's arm goes on moving meanwhile (and the key's press sets off early as any press does)."""
    from typist.robot_model import ARMS
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=1)
    presses = []        # [arm, whether the other arm was moving when this press was sent, held?]
    press, hold = driver.press, driver.hold_press

    def logged_press(arm, *args, **kwargs):
        other = ARMS[1 - ARMS.index(arm)]
        presses.append([arm, driver.moving(set(driver.model.arms[other].joints)), False])
        return press(arm, *args, **kwargs)

    def logged_hold(arm):
        next(p for p in reversed(presses) if p[0] == arm)[2] = True
        return hold(arm)

    monkeypatch.setattr(driver, "press", logged_press)
    monkeypatch.setattr(driver, "hold_press", logged_hold)
    text = "Oh, He said: OK Jo!"
    assert type_text(driver, kb, cal.frame, text, editor).exact
    shifts = [p for p in presses if p[2]]
    assert len(shifts) >= 4
    assert sum(moving for _, moving, _ in shifts) >= 2, f"{shifts}: every Shift waited for the other arm to stop"


def test_the_planners_arm_clearance_is_the_urdf_shapes_distance():
    """The typing planner's own model of the arms' clearance (hpp-fcl through placo) agrees with
    PyBullet's closest points on the same URDF, over poses near and far, touching or not."""
    from arm_clearance import MODEL, ArmClearance

    from typist.arm_clearance import ArmClearance as PlannerClearance
    from typist.kinematics import DualArmIK
    ik, planner, pybullet_view = DualArmIK(MODEL), PlannerClearance(MODEL), ArmClearance()
    q0 = ik.home().q
    rng = np.random.default_rng(3)
    both = []
    for _ in range(16):
        x, gap = rng.uniform(0.25, 0.40), rng.uniform(0.03, 0.14)
        y = rng.uniform(-0.08, 0.08)
        sol = ik.solve({"left": np.array([x, y + gap / 2, -0.05]), "right": np.array([x + rng.uniform(-0.03, 0.03),
                        y - gap / 2, -0.05])}, q0, lock_torso=True)
        both.append((planner.distance(sol.q), min(pybullet_view.distance(sol.q), 0.05)))
    planned, measured = np.array(both).T
    near = measured < 0.05          # PyBullet's query looks no further than 5 cm
    assert near.sum() >= 4 and (planned[near] < 0).any() and (planned[near] > 0).any()
    assert np.abs(planned[near] - measured[near]).max() < 1.5e-3     # 0.8 mm apart at most, seed 3
    assert (planned[~near] >= 0.05 - 1e-3).all()


def test_keys_too_close_across_the_split_go_to_one_arm(sim):
    """'t' then 'h' lie on the two arms' sides but too close for both hands at once: one arm presses
    both (only keys by the split change hands), and the text still comes out exact."""
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=2)
    writer = Typewriter(driver, kb, cal.frame, editor)
    text = " the the "
    before, after = plan_strokes(kb, text), writer.plan(text)
    assert [s.arm for s in before if s.char in "th"] == ["left", "right"] * 2
    pairs = [(after[i].arm, after[i + 1].arm) for i, ch in enumerate(text[:-1]) if text[i:i + 2] == "th"]
    assert pairs and all(a == b for a, b in pairs)
    for s, was in zip(after, before):
        assert s.arm == was.arm or abs(s.key.center[0] - split_x(kb)) <= kb.pitch[0] or s.char == " "
    assert writer.type_text(text).exact


def test_a_run_of_spaces_the_arms_take_turns_on_waits_for_the_space_bar_to_come_up(sim):
    """Three spaces, the arms taking turns on the space bar: a press that set off the tick the one
    before it registered met the bar still down, pushed it to its bottom and registered nothing (the
    run made up for it by pressing again: a lost keystroke noticed). Each press now waits for the bar."""
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=0)
    assert [s.arm for s in plan_strokes(kb, "x   y")][1:4] == ["right", "left", "right"]
    report = type_text(driver, kb, cal.frame, "x   y", editor)
    assert report.exact
    assert not [i for i in driver.incidents if "registered nothing" in i["what"]], driver.incidents
    space = kb.find("space").index
    assert sum(e.down and e.key_index == space for e in report.events) == 3


def test_an_arm_whose_way_runs_past_the_other_finger_waiting_lowered_does_not_wait_forever(sim, monkeypatch):
    """The other arm at rest over its next key, its finger lowered there to wait for this press, and
    this arm's way to its key running past that hand: neither will make way, so both move together
    (_PathsCross) at once, not after waiting for ever (E seed 61 randomised hung there on "pay $"). And
    an arm that waits for its way for WAIT_FOR_WAY_S, whatever holds it, moves with the other too."""
    from typist.typewriter import TYPING_HOVER_M, WAIT_FOR_WAY_S, Typewriter, _PathsCross
    kb = builtin_keyboard("E")
    driver, cal, editor = calibrated(sim, kb, seed=61)
    tw = Typewriter(driver, kb, cal.frame, editor)
    space, key = kb.find("space"), kb.find("n")
    left_goal, right_goal = tw.hover(space, "left"), tw.hover(key, "right")
    tw._move({"left": left_goal, "right": tw.hover(kb.find("p"), "right")})
    tw._tops["left"][space.index] = float(left_goal[2]) - TYPING_HOVER_M         # as if a press had found it
    tw._upcoming = ("left", space, left_goal)
    tw._lower_waiting()
    assert "left" in tw._lowered
    monkeypatch.setattr(tw, "_keeps_clear", lambda arm, goal: False)    # its way runs past the left hand
    advance, ticks = driver.advance, []

    def counted(dt):
        ticks.append(dt)
        assert len(ticks) < 2000, "the arm waited on for its way"
        return advance(dt)

    monkeypatch.setattr(driver, "advance", counted)
    with pytest.raises(_PathsCross):
        tw._move_overlapped("right", right_goal, "left", None, False)
    assert len(ticks) <= 1 and tw._pending == []
    # Whatever else holds it (here: the left finger never clear), it moves on after WAIT_FOR_WAY_S.
    tw._lowered.clear()
    monkeypatch.setattr(tw, "_is_clear", lambda arm: arm != "left")
    start = driver.time()
    with pytest.raises(_PathsCross):
        tw._move_overlapped("right", right_goal, "left", None, False)
    assert WAIT_FOR_WAY_S <= driver.time() - start <= WAIT_FOR_WAY_S + 0.05


def test_going_home_from_over_the_keys_lifts_the_fingers_before_it_sweeps_them_home(sim):
    """Home is a joint-space move; from just over the keys it swept the left finger through 'd', 's',
    'a' and caps lock (laptop-b, seed 19 randomised, after "The quick b": where typing goes home to look
    for a bumped keyboard again). Fingertips near the table go straight up first: nothing registers."""
    from typist.motion import LOW_M, go_home
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("laptop-b")
    driver, _ = sim(kb, seed=19, randomize=True)
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    Typewriter(driver, kb, cal.frame, editor).type_text("The quick b")
    driver.keystrokes()
    tips = driver.tip_positions()
    assert all(tips[arm][2] < driver.table_z + LOW_M for arm in tips)       # typing's hover: low
    go_home(driver)
    assert [e.name for e in driver.keystrokes() if e.down] == []
    home = driver.ik.tip_positions(driver.ik.home().q)
    assert all(np.linalg.norm(driver.tip_positions()[arm] - home[arm]) < 2e-3 for arm in home)


def laptop_a_seed_131(sim):
    """laptop-a, seed 131 randomised, calibrated: its arms' forward kinematics put the home row's key
    tops about 2 mm apart."""
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("laptop-a")
    driver, _ = sim(kb, seed=131, randomize=True)
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    return kb, Typewriter(driver, kb, cal.frame, editor)


def test_a_waiting_finger_comes_down_by_its_own_arms_key_heights(sim):
    """Each arm's forward kinematics carries its own joints' zero offsets: on laptop-a, seed 131
    randomised, the right arm's presses put the home row's tops about 2 mm lower than the left arm's
    do. The left finger, waiting over 's' while the right arm typed "'", came down by the right arm's
    heights, pressed 's' before its turn, and did so again on every retry (the run stopped). Lowered
    by its own arm's heights only, "l's" types exactly."""
    kb, tw = laptop_a_seed_131(sim)
    report = tw.type_text("l's")
    assert report.typed == "l's" and report.exact, report
    assert report.wrong_keystrokes == 0 and report.corrections == 0
    # The premise: the two arms measured the same row's tops apart by more than the landing margin.
    left, right = tw._tops["left"][kb.find("s").index], tw._tops["right"][kb.find("l").index]
    assert abs(left - right) > 1.5e-3


def typing_after_calibration(sim, monkeypatch, text: str, moves: bool = False):
    """laptop-a seed 131 randomised, calibrated, then `text` typed as `typist type` types it (with
    calibration's key tops); returns the keyboard, the calibration, the report and each lowering
    and press of a finger, (what, arm), in order (with `moves`, each arm's motions too, ("move", arm))."""
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("laptop-a")
    driver, _ = sim(kb, seed=131, randomize=True)
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    acts, lower, press = [], driver.lower, driver.press
    monkeypatch.setattr(driver, "lower", lambda arm, *args: (acts.append(("lower", arm)), lower(arm, *args))[1])
    monkeypatch.setattr(driver, "press", lambda arm, *a, **kw: (acts.append(("press", arm)), press(arm, *a, **kw))[1])
    if moves:
        move_path = driver.move_path

        def noting_moves(waypoints):
            acts.extend(("move", arm) for arm in ARMS if set(waypoints[0]) & set(driver.model.arms[arm].joints))
            return move_path(waypoints)
        monkeypatch.setattr(driver, "move_path", noting_moves)
    report = Typewriter(driver, kb, cal.frame, editor, tops=cal.key_tops).type_text(text)
    return kb, cal, report, acts


def test_the_same_key_again_is_pressed_from_where_the_arm_is(sim, monkeypatch):
    """The two Backspaces that erase calibration's 'a' and 'l': the first finds the number row's top,
    which brings that key's hover point 3 mm down, and the second is pressed from where the first left
    the arm (the finger goes the 3 mm), with no move of the right arm between them."""
    kb, cal, report, acts = typing_after_calibration(sim, monkeypatch, "x", moves=True)
    assert report.typed == "x" and report.exact, report
    right = [what for what, arm in acts if arm == "right"]
    first = right.index("press")
    assert right[first + 1] == "press", right           # the second Backspace: no move before it


def test_calibrations_presses_tell_each_arm_its_home_rows_tops_and_the_first_wait_is_low(sim, monkeypatch):
    """Calibration's reference presses found 'a''s top (left arm) and 'l''s (right arm), each by its own
    arm's forward kinematics (on laptop-a seed 131 randomised, about 2 mm apart). Typing given them
    has the left finger wait low over 's' while the right arm types "l'": its first home-row key,
    where without them it waited at the full hover height."""
    kb, cal, report, acts = typing_after_calibration(sim, monkeypatch, "l's")
    a, l = kb.find("a").index, kb.find("l").index
    assert set(cal.key_tops["left"]) == {a} and set(cal.key_tops["right"]) == {l}, cal.key_tops
    assert abs(cal.key_tops["left"][a] - cal.key_tops["right"][l]) > 1.5e-3     # each arm's own heights
    assert report.typed == "l's" and report.exact and report.corrections == 0, report
    left = [what for what, arm in acts if arm == "left"]
    assert left[:2] == ["lower", "press"], acts         # the left finger waited low before its first press


def test_a_finger_waits_low_over_a_row_its_arm_has_not_pressed_by_the_rows_it_has(sim, monkeypatch):
    """The left arm has pressed only 'a' (calibration): waiting over 'c', a row nearer, while the right
    arm types 'k', its finger comes down to ROW_RISE_M above 'a''s top (plus the landing margin), not
    to the top of a row it has not felt, and the text comes out exact with nothing pressed early."""
    kb, cal, report, acts = typing_after_calibration(sim, monkeypatch, "kc")
    assert report.typed == "kc" and report.exact and report.corrections == 0 and report.wrong_keystrokes == 0
    left = [what for what, arm in acts if arm == "left"]
    assert left[:2] == ["lower", "press"], acts


def ready_to_type(sim, name, seed: int, **scene):
    """Keyboard `name`'s (a built-in's name, or a Keyboard) randomised scene `seed` (with `scene`'s
    options: tilt_deg), calibrated with the defaults; returns the keyboard, the ground truth and a
    Typewriter as `typist type` makes it (the computer showing calibration's keys, calibration's key tops)."""
    from typist.typewriter import Typewriter
    kb = builtin_keyboard(name) if isinstance(name, str) else name
    driver, truth = sim(kb, seed=seed, randomize=True, **scene)
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    return kb, truth, Typewriter(driver, kb, cal.frame, editor, tops=cal.key_tops)


def test_on_a_keyboard_up_on_its_feet_nothing_is_pressed_early(sim):
    """Keyboard C tilted 6 degrees (2 mm a row), randomised: the right arm has felt the number row
    (Backspace), the home row (calibration's 'l') and the space bar's row when its finger waits over
    'u', three rows up from the space bar. By the space bar's top and 1.5 mm a row it came down 1.5 mm
    too low and put 'u' down before its turn (two corrections); by the steepest rise between the rows
    it felt, it waits high enough."""
    _, _, writer = ready_to_type(sim, "C", 0, tilt_deg=6)
    report = writer.type_text("The 7 quick")
    assert report.typed == "The 7 quick" and report.exact, report
    assert report.corrections == 0 and report.wrong_keystrokes == 0, report


def test_on_a_keyboard_up_on_its_feet_a_raised_rows_keystroke_counts_for_its_own_press(sim, monkeypatch):
    """Keyboard A tilted 6 degrees: the number row stands 4 mm over the home row, so its keys register
    before the finger has extended the 5 mm a flat row needs. Each press still takes its keystroke as
    its own (it used to read it as another's and run on to the stroke's end, about 100 ms a stroke)."""
    import typist.typewriter as tw_module
    from typist.typewriter import Typewriter
    kb = builtin_keyboard("A")
    driver, _ = sim(kb, seed=0, randomize=True, tilt_deg=6)
    cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    results, press_once = [], tw_module.press_once
    monkeypatch.setattr(tw_module, "press_once", lambda *a, **kw: results.append(press_once(*a, **kw)) or results[-1])
    report = Typewriter(driver, kb, cal.frame, editor, tops=cal.key_tops).type_text("5 8")
    assert report.typed == "5 8" and report.exact and report.corrections == 0, report
    pressed = [r.event.name if r.event else None for r in results]
    assert pressed[-3:] == ["5", "space", "8"], pressed


@pytest.mark.parametrize("tilt", [10, 15])
def test_on_a_keyboard_steeply_up_on_its_feet_the_finger_keeps_over_the_back_rows(sim, tilt):
    """Keyboard A tilted 10 degrees: the number row stands 6.7 mm over the home row. A fingertip moving
    at 6 mm over the home row's height (the key frame's) ran through Backspace's cap, which stayed
    down ("stuck"), and typing stopped at its first Backspace. Over a row its arm has not pressed, the
    fingertip keeps over the most that row may stand by the rows the arm has felt; over a felt row,
    over that row's own height. At 15 degrees (the most `--tilt` takes) the number row stands 10.2 mm
    high: a row's rise guessed at 1.5 mm (9 mm in all, with the hover) put the finger inside the
    first Backspace, which registered once and then never again ("dead"); until a rise is felt, a
    row behind may stand as high as on the steepest keyboard."""
    _, _, writer = ready_to_type(sim, "A", 0, tilt_deg=tilt)
    report = writer.type_text("5 8 b")
    assert report.typed == "5 8 b" and report.exact, report


def test_a_key_far_behind_the_home_row_is_pressed_from_lower_once_the_stroke_runs_out(sim, tmp_path):
    """A layout with Backspace on a row of its own 4.6 rows behind the home row. Until a rise is felt,
    a row that far behind may stand 23 mm over the home row (the steepest keyboard's), and the finger,
    waiting over that, ran its 25 mm stroke out 2 mm over this flat keyboard's key. That was judged "no
    key there" ten times, and typing gave up erasing calibration's "al". A press that runs its stroke
    out where the key may still lie deeper tells how high the key cannot stand: the next starts lower."""
    from layouts import ansi_60_rows, write_layout
    rows = ansi_60_rows()
    rows[0] = rows[0][:-2]
    kb = load_keyboard(write_layout(tmp_path, [{"name": "backspace-far-behind"},
                                               [{"x": 13, "w": 2}, "Backspace"], [{"y": 1.6}, *rows[0]],
                                               *rows[1:]]))
    _, truth, writer = ready_to_type(sim, kb, 1)
    report = writer.type_text("ab")
    assert report.typed == "ab" and report.exact, report
    noticed = [r["what"] for r in writer.driver.incidents]
    assert any("ran its stroke out" in w for w in noticed) and not any("no key there" in w for w in noticed), noticed


def test_a_key_out_of_reach_stops_the_run_before_its_text_with_calibrations_keys_erased(sim, monkeypatch):
    """A key the text needs out of its arm's reach where the keyboard lies stops the run before any of
    the text is typed; what calibration typed ('al') is erased first, so the computer shows what it
    showed before (the stop said "nothing was typed" while 'al' stood)."""
    from typist.typewriter import Typewriter, TypingAborted
    kb, _, writer = ready_to_type(sim, "E", 0)
    hover = Typewriter.hover
    monkeypatch.setattr(Typewriter, "hover", lambda self, key, arm=None: np.array([1.2, 0.0, 0.3])
                        if key.name == "z" else hover(self, key, arm))
    assert writer.editor.text == "al"
    with pytest.raises(TypingAborted, match="the 'z' key is out of the left arm's reach") as stop:
        writer.type_text("zap")
    assert stop.value.typed == "" and writer.editor.text == ""


def test_caps_lock_found_on_is_pressed_off_before_the_first_small_letter(sim, capsys, monkeypatch):
    """Where the keyboard's light says Caps Lock is on before typing begins (Driver.caps_lock_on: the
    real robot's keyboard), typing presses it off before the first small letter and says so; the
    simulated computer starts with it off unless told."""
    import json

    from typist import cli
    from typist.drivers.sim import SimDriver
    # The light: on at the start, then toggled by every Caps Lock keystroke the computer gets.
    monkeypatch.setattr(SimDriver, "caps_lock_on",
                        lambda self: sum(e.down and e.name == "caps lock" for e in self.key_log) % 2 == 0, raising=False)
    code = cli.main(["type", "hi There", "--keyboard", "E", "--json"])
    run = json.loads(capsys.readouterr().out)
    assert code == 0 and run["typed"] == "hi There" and run["exact"], run
    assert any("Caps Lock was on at the start" in r["what"] for r in run["recovered"]), run["recovered"]


def test_the_idle_arm_makes_way_for_the_other_arms_next_keys_at_once(sim, monkeypatch):
    """laptop-a seed 3 randomised, "over the lazy": the right arm presses the space, then the left
    types 't', 'h', 'e'. The right hand, waiting for its next space, was in the way of 't' and then of
    'h': it moved out twice, the left arm waiting for it each time (129 ms at 'h'). It now waits clear
    of the other arm's next keys (up to two) at once: one move out of the way, none at 'h'."""
    import typist.typewriter as tw_module
    _, _, writer = ready_to_type(sim, "laptop-a", 3)
    log, send, stroke = [], tw_module.Typewriter._send_pending, tw_module.Typewriter._stroke

    def sending(self):
        before = [a for a, _ in self._pending]
        send(self)
        log.extend(("sets off", a) for a in before if a not in {b for b, _ in self._pending})

    def stroking(self, s, strokes, n):
        log.append(("stroke", s.key.name))
        return stroke(self, s, strokes, n)
    monkeypatch.setattr(tw_module.Typewriter, "_send_pending", sending)
    monkeypatch.setattr(tw_module.Typewriter, "_stroke", stroking)
    report = writer.type_text("over the lazy")
    assert report.exact and report.corrections == 0, report
    t = log.index(("stroke", "t"))
    during_t_and_h = log[t:log.index(("stroke", "e"), t)]
    assert during_t_and_h.count(("sets off", "right")) == 1, during_t_and_h


def test_a_waiting_finger_stays_over_its_keys_top_however_late_its_last_keystroke_was_read(sim, monkeypatch):
    """laptop-b (0.65 mm actuation), seed 9802 randomised: a keystroke is read at the control tick after
    its switch actuated, the finger up to 1 mm further on, so a press says its key's top is lower than
    it is. The right finger waiting over the space bar by its one press of it rested 0.35 mm inside
    the bar's cap, 0.3 mm from putting it down (on a longer text it did, and it was erased). Every
    finger waiting low stays over its key's true top (the simulator's truth checks; typing never sees it)."""
    import typist.typewriter as tw_module
    kb, truth, writer = ready_to_type(sim, "laptop-b", 9802)
    above, press = [], tw_module.Typewriter._press

    def noting_waiting_fingers(self, stroke):
        if stroke.arm in self._lowered:     # it has waited low over this key until now
            above.append((truth.tips()[stroke.arm][2] - truth.key_centre(stroke.key.index)[2]) * 1000)
        return press(self, stroke)
    monkeypatch.setattr(tw_module.Typewriter, "_press", noting_waiting_fingers)
    report = writer.type_text(PANGRAM)
    assert report.exact and report.corrections == 0, report
    assert len(above) >= 5 and min(above) > 0.5, above


def test_a_waiting_finger_that_puts_its_key_down_early_goes_up_and_waits_higher(sim, monkeypatch):
    """Should a waiting finger's height for its key still be too low (here, as it was before the test
    above's fix: the left arm given the right arm's height for 's', 2 mm too low, and that less the
    margin typing keeps for a keystroke read late, so that the finger still comes down 2 mm too low), the early key-down
    is the lowered finger's, not the other arm's press: the finger goes up at once, its arm takes that
    key's top from where it registered, and the editor erases the early character. Without that the
    finger came down early on every retry and the run stopped."""
    kb, tw = laptop_a_seed_131(sim)
    own_top, s, l = tw._top_of, kb.find("s"), kb.find("l")

    def too_low_for_s(key, arm):
        if arm == "left" and key.index == s.index and s.index not in tw._tops["left"]:
            right = tw._tops["right"].get(l.index)
            return None if right is None else right - tw._seen_late
        return own_top(key, arm)
    monkeypatch.setattr(tw, "_top_of", too_low_for_s)
    report = tw.type_text("l's")
    assert report.typed == "l's" and report.exact, report
    assert report.corrections >= 1                      # it did come down early, and was erased
    assert tw._tops["left"][s.index] > tw._tops["right"][l.index] + 1.5e-3   # and learnt its height



def test_a_waiting_finger_trusts_the_highest_top_its_arm_found_in_the_row():
    """One press whose keystroke came late (its fingertip already deeper) puts that key's top low: on
    laptop-b seed 501 randomised, 'm' 1.1 mm under 'n', 'b', ',' and '.', and the finger waiting over
    'm' pressed it early. The height a finger waits at is its arm's highest in the row, its own key's
    included; in a row that arm has not pressed, what its felt rows allow: a row behind may stand as
    much higher as on the steepest keyboard until two rows are felt, then by the steepest rise either
    arm felt (a tilt is the keyboard's), a row in front ROW_RISE_M higher; the other arm's heights are
    never used."""
    from types import SimpleNamespace

    from typist.typewriter import STEEPEST_TILT_DEG, Typewriter
    kb = builtin_keyboard("laptop-b")
    steep = np.tan(np.radians(STEEPEST_TILT_DEG)) * kb.pitch[1] / 1000
    idx = {name: kb.find(name).index for name in ("m", "n", ",", "v", "a", "l", "p")}
    tw = Typewriter.__new__(Typewriter)        # the height rules alone, no robot
    tw.keyboard, tw.backspace = kb, SimpleNamespace(key=kb.find("backspace"))
    tw._tops = {"right": {idx["m"]: -0.14513, idx["n"]: -0.14401, idx[","]: -0.14402}, "left": {idx["a"]: -0.1430}}
    tw._under = {"left": {}, "right": {}}
    top_of, span = Typewriter._top_of, Typewriter._top_span
    assert top_of(tw, kb.find("m"), "right") == pytest.approx(-0.14401)     # not its own -0.14513
    assert top_of(tw, kb.find("b"), "right") == pytest.approx(-0.14401)     # the row's, never the left arm's
    # Rows the arm has not pressed, no rise measured yet: behind, the steepest keyboard's rise a row;
    # in front, ROW_RISE_M a row.
    assert top_of(tw, kb.find("l"), "right") == pytest.approx(-0.14401 + steep)
    assert top_of(tw, kb.find("7"), "right") == pytest.approx(-0.14401 + 3 * steep)
    assert top_of(tw, kb.find("q"), "left") == pytest.approx(-0.1430 + steep)   # never the right arm's
    assert span(tw, kb.find("v"), "left") == pytest.approx((-0.1430 - steep, -0.1430 + ROW_RISE_M))
    # Two felt rows 2.5 mm a row apart (a keyboard up on its feet): that rise a row on, behind.
    tw._tops["left"] = {idx["v"]: -0.1430, idx["a"]: -0.1405}
    assert top_of(tw, kb.find("q"), "left") == pytest.approx(-0.1405 + 0.0025)
    # ... the right arm, which felt only its bottom row, takes that rise from the left arm's rows,
    assert top_of(tw, kb.find("l"), "right") == pytest.approx(-0.14401 + 0.0025)
    # ... and a row in front may stand as low as that rise makes it, as high as ROW_RISE_M a row.
    assert span(tw, kb.find("space"), "left") == pytest.approx((-0.1430 - 0.0025, -0.1430 + ROW_RISE_M))
    tw._tops["left"] = {}
    assert top_of(tw, kb.find("a"), "left") is None                         # no press of that arm has told


def test_a_run_of_spaces_the_arms_take_in_turns_reports_no_chattering(sim):
    """Four spaces typed by the two arms in turn: each press's keystroke is its own, not a second one
    of the other arm's press on the same space bar (which `recovered` reported as a chattering switch
    on a clean run)."""
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=1)
    report = type_text(driver, kb, cal.frame, "if x:    y", editor)
    assert report.exact and report.corrections == 0
    arms = [s.arm for s in plan_strokes(kb, "if x:    y") if s.key.name == "space"]
    assert len(set(arms)) == 2                     # the premise: both arms press the space bar
    assert not [i for i in driver.incidents if "chattering" in i["what"]], driver.incidents


def test_a_capital_with_its_only_shift_on_its_own_side_is_typed_with_caps_lock(tmp_path):
    kb = one_shift_60(tmp_path)
    by_char = {s.char: s for s in plan_strokes(kb, "Hi All")}
    assert by_char["H"].shift is not None and not by_char["H"].caps     # the left arm holds Shift for 'H'
    assert by_char["A"].shift is None and by_char["A"].caps             # no Shift on the right
    caps = kb.find("caps lock")
    with pytest.raises(TypingError, match="needs a Shift key on the other arm's side"):
        plan_strokes(kb, "A", avoid=frozenset({caps.index}))


def test_with_no_shift_on_the_other_side_nor_caps_lock_the_other_arm_presses_the_key_across_the_middle(sim, tmp_path):
    """A 60% board with neither a right Shift nor Caps Lock: a left-side capital near the middle ('G',
    'F') is pressed by the right arm, across the split, while the left arm holds the left Shift (it
    was refused: "needs a Shift key on the other arm's side"). Not a key far past the middle ('A':
    out of the other arm's way) nor one so near the Shift that the hands would touch ('Z')."""
    from layouts import ansi_60_rows, write_layout

    from typist.keyboard import load_keyboard
    rows = ansi_60_rows()
    rows[3][-1], rows[2][1] = "Fn", "Ctrl"
    kb = load_keyboard(write_layout(tmp_path, [{"name": "one-shift-no-caps"}, *rows]))
    g = plan_strokes(kb, "G")[0]
    assert g.arm == "right" and g.shift is not None and g.shift.center[0] < g.key.center[0]
    for far in ("A", "Z"):
        with pytest.raises(TypingError, match="needs a Shift key on the other arm's side"):
            plan_strokes(kb, far)
    driver, cal, editor = calibrated(sim, kb, seed=3)
    report = type_text(driver, kb, cal.frame, "Go Fred", editor)
    assert report.typed == "Go Fred" and report.exact and report.wrong_keystrokes == 0, report
    assert driver.safety.summary()["violations"] == 0


def test_caps_lock_is_kept_as_each_letter_wants_it(sim, tmp_path):
    # On a 60% board with no right Shift, Caps Lock already on (a press the typing did not mean: every
    # letter would come out a capital, and retyping one would not help): it is pressed off before 'H'
    # (with a note), on for "ALL" (no Shift on the left arm's other side), off for the last 'a', and
    # left off at the end.
    kb = one_shift_60(tmp_path)
    driver, cal, editor = calibrated(sim, kb, seed=4)
    caps = kb.find("caps lock")
    editor.feed([KeyEvent(caps.index, caps.name, True, driver.time()), KeyEvent(caps.index, caps.name, False, driver.time())])
    report = type_text(driver, kb, cal.frame, "Hi ALL a", editor)
    assert report.typed == "Hi ALL a" and not editor.caps_lock
    downs = [e.name for e in report.events if e.down]
    assert downs.count("caps lock") == 3 and report.corrections == 0
    assert [i["what"] for i in driver.incidents].count("Caps Lock was on (a press not meant for it); it was pressed off") == 1


def test_capitals_in_a_row_that_would_take_many_shifts_are_typed_with_caps_lock(sim):
    """'HELLO WORLD' changes the Shift arm at almost every letter (ten Shift presses): it is typed with
    Caps Lock on, pressed on before 'H' and off before the small letter after it. 'NASA' (two Shifts:
    the right arm holds one for 'ASA') and a capital alone keep their Shifts."""
    from typist.typewriter import CAPS_RUN_SHIFTS
    kb = builtin_keyboard("A")
    text = "HELLO WORLD or NASA"
    plan = plan_strokes(kb, text)
    assert all(s.caps and s.shift is None for s in plan[:11] if s.char != " ")
    assert all(s.shift is not None and not s.caps for s in plan[-4:])
    assert CAPS_RUN_SHIFTS > 2
    driver, cal, editor = calibrated(sim, kb, seed=7)
    report = type_text(driver, kb, cal.frame, text, editor)
    assert report.exact and report.corrections == 0 and not editor.caps_lock
    downs = [e.name for e in report.events if e.down]
    assert downs.count("caps lock") == 2 and downs.index("caps lock") < downs.index("h")
    assert not driver.incidents, driver.incidents


def test_a_caps_lock_whose_light_does_not_follow_it_is_left_for_shift(sim, monkeypatch):
    """A computer that takes the Caps Lock key for another (remapped, as many users have it): the
    keyboard's light stays off after the press, the editor (typing's model of the computer, which saw
    a Caps Lock keystroke) takes the light's word, and the capitals of 'HELLO WORLD' get their Shifts.
    Without the light the model would say "HELLO" where that computer shows "hello"."""
    from typist.drivers.sim import SimDriver
    kb = builtin_keyboard("A")
    driver, cal, editor = calibrated(sim, kb, seed=7)
    monkeypatch.setattr(SimDriver, "caps_lock_on", lambda self: False, raising=False)
    report = type_text(driver, kb, cal.frame, "HELLO WORLD ok", editor)
    assert report.exact and not editor.caps_lock
    assert [e.name for e in report.events if e.down].count("caps lock") == 1
    assert any("light did not follow" in i["what"] for i in driver.incidents), driver.incidents
    remapped = Editor(kb)                # the computer itself: every keystroke but Caps Lock's
    remapped.feed([e for e in driver.key_log if e.name != "caps lock"])
    assert remapped.text == "HELLO WORLD ok"
