"""Keystrokes come from physics: a key registers only when its switch travels past actuation."""
import numpy as np
import pytest

from typist.keyboard import builtin_keyboard
from typist.motion import HOVER_M, move_tips_and_wait, wait_retracted

KB = builtin_keyboard("A")


def over(truth, key, hover=HOVER_M):
    return truth.key_centre(key.index) + [0, 0, hover]


def run(driver, seconds):
    events = []
    for _ in range(int(seconds / driver.control_dt)):
        driver.advance(driver.control_dt)
        events += driver.keystrokes()
    return events


def test_a_press_registers_once_and_the_stop_holds(sim):
    driver, truth = sim(KB, seed=2)
    world = driver._world
    g = KB.find("g")
    move_tips_and_wait(driver, {"left": over(truth, g)})
    assert driver.keystrokes() == []
    driver.press("left")
    travel = []
    events = []
    for _ in range(60):
        driver.advance(driver.control_dt)
        events += driver.keystrokes()
        travel.append(world.key_travel(g.index))
    assert max(travel) <= KB.travel_mm / 1000 + 1e-6          # never past the stop (2 N finger)
    assert max(travel) > KB.actuation_mm / 1000
    driver.release("left")
    events += wait_retracted(driver, "left") + run(driver, 0.2)
    assert [(e.name, e.down) for e in events] == [("g", True), ("g", False)]
    down, up = events
    assert up.time > down.time
    # Nothing else moved: every other key is at rest.
    assert max(world.key_travel(k.index) for k in KB.keys if k.index != g.index) < 1e-5


def test_a_keyboard_up_on_its_feet_rises_towards_the_back_and_its_front_keys_still_register(sim):
    """Tilted 6 degrees about its home row (the layout's height is the home row's), the number row's
    tops stand two rows' rise higher and the bottom row's one lower, and a press on the lowest keys
    still travels past actuation (the case stays under them). A keyboard too thin for the tilt is
    refused, not built with keys that cannot travel."""
    driver, truth = sim(KB, seed=2, tilt_deg=6)
    rise = np.tan(np.radians(6)) * KB.pitch[1] / 1000
    top = {name: truth.key_centre(KB.find(name).index)[2] for name in ("5", "g", "b", "a")}
    assert top["5"] - top["g"] == pytest.approx(2 * rise, abs=2e-4)
    assert top["b"] - top["g"] == pytest.approx(-rise, abs=2e-4)
    assert top["a"] == pytest.approx(truth.table_z + KB.height_mm / 1000)      # the home row as laid out
    left_ctrl = min((k for k in KB.keys if k.center[0] < 0), key=lambda k: k.center[1])   # a bottom-row key
    move_tips_and_wait(driver, {"left": over(truth, left_ctrl)})
    driver.press("left")
    events = run(driver, 0.3)
    driver.release("left")
    assert [(e.name, e.down) for e in events][:1] == [(left_ctrl.name, True)], events
    with pytest.raises(ValueError, match="too thin"):
        sim(builtin_keyboard("laptop-a"), seed=2, tilt_deg=10)


def test_a_low_keyboards_keycaps_are_thinner_and_its_keys_still_register(sim, tmp_path):
    """Key tops 8 mm over the table with 1.5 mm of travel (a slim wireless board): 6 mm keycaps sat on
    the thinnest case, no key moved and calibration's presses stalled 1.8 mm down with nothing typed.
    The simulator builds thinner caps where the keyboard leaves no room; one with no room for its
    travel at all is refused."""
    from layouts import ansi_60_rows, write_layout

    from typist.keyboard import load_keyboard
    low = load_keyboard(write_layout(tmp_path, [{"name": "slim", "height_mm": 8, "travel_mm": 1.5,
                                                 "actuation_mm": 0.8}, *ansi_60_rows()]))
    driver, truth = sim(low, seed=2)
    g = low.find("g")
    assert truth.key_centre(g.index)[2] == pytest.approx(truth.table_z + 0.008)
    move_tips_and_wait(driver, {"left": over(truth, g)})
    driver.press("left")
    events = run(driver, 0.3)
    driver.release("left")
    assert [(e.name, e.down) for e in events][:1] == [("g", True)], events
    too_low = load_keyboard(write_layout(tmp_path, [{"name": "too-low", "height_mm": 5, "travel_mm": 1.5, "actuation_mm": 0.8},
                                                    *ansi_60_rows()], "too-low.json"))
    with pytest.raises(ValueError, match="no room for 1.5 mm of travel"):
        sim(too_low, seed=2)


def test_hovering_touching_or_pushing_below_the_spring_force_registers_nothing(sim):
    driver, truth = sim(KB, seed=2)
    world = driver._world
    h = KB.find("h")
    # Finger tip 0.5 mm above the keycap: "near" is not a keystroke.
    move_tips_and_wait(driver, {"right": over(truth, h, 0.0005)})
    assert run(driver, 0.3) == []
    # Resting on the key with a force below its spring (0.2 of the 2 N cap = 0.4 N < 0.55 N).
    driver.press("right", force_fraction=0.2)
    assert run(driver, 0.5) == []
    assert world.key_travel(h.index) < KB.actuation_mm / 1000
    # The full force pushes it through.
    driver.press("right", force_fraction=1.0)
    assert [e.name for e in run(driver, 0.3) if e.down] == ["h"]


def test_pressed_keys_change_colour(sim):
    from typist.drivers._pybullet import p
    driver, truth = sim(KB, seed=2)
    world = driver._world
    j = KB.find("j")
    colour = lambda: p.getVisualShapeData(world.key_bodies[j.index], physicsClientId=world.client)[-1][7]
    rest = colour()
    move_tips_and_wait(driver, {"right": over(truth, j)})
    driver.press("right")
    run(driver, 0.15)
    assert not np.allclose(colour(), rest)
    driver.release("right")
    run(driver, 0.3)
    assert np.allclose(colour(), rest)


class _EveryKey(set):
    """Stands in for the world's set of keys to read: every key, every tick (as before keys slept)."""

    def discard(self, _):
        pass


def test_keys_at_rest_asleep_and_unread_give_the_keystrokes_of_keys_always_awake_and_read(sim):
    """Keys at rest sleep in the physics and are not read until the robot touches them: presses,
    a held key, its release and its travel are those of a keyboard whose every key is awake and read
    at every tick."""
    from typist.drivers._pybullet import p

    def presses(awake):
        driver, truth = sim(KB, seed=2)
        world = driver._world
        if awake:
            for body in world.key_bodies:
                p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_WAKE_UP, physicsClientId=world.client)
                p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
                                 physicsClientId=world.client)
            world._keys_moving = _EveryKey(range(len(KB.keys)))
        keys = [KB.find(n) for n in ("g", "t")]
        events, travel = [], []
        for key in keys:
            move_tips_and_wait(driver, {"left": over(truth, key)})
            driver.press("left")
            for _ in range(40):
                driver.advance(driver.control_dt)
                events += driver.keystrokes()
                travel.append(round(world.key_travel(key.index), 9))
            driver.release("left")
            events += wait_retracted(driver, "left") + run(driver, 0.1)
        return [(e.name, e.down, round(e.time, 9)) for e in events], travel

    asleep, awake = presses(False), presses(True)
    assert [(n, d) for n, d, _ in asleep[0]] == [("g", True), ("g", False), ("t", True), ("t", False)]
    assert asleep == awake


def test_a_key_held_still_near_its_actuation_point_by_a_stiff_arm_registers_once(sim):
    """The real arm presses with its own joints (the emulator's arm is as stiff) and holds still
    while the key's report travels: held just past a laptop key's actuation point, Bullet drops the
    finger's contact for a tick now and then and the key springs up past its 0.25 mm hysteresis for
    4 ms. Its release is not reported until the switch has stayed open for the debounce time, so the
    key registers once ('j' held 0.05 mm past its actuation point registered 15 times in 0.3 s when
    releases were reported at once)."""
    kb = builtin_keyboard("laptop-b")
    driver, truth = sim(kb, seed=2)
    downs = []
    for name, past in (("j", 0.05), ("k", 0.1), ("l", 0.15)):       # mm past actuation
        key = kb.find(name)
        move_tips_and_wait(driver, {"right": over(truth, key, 0.004)})
        driver.keystrokes()
        move_tips_and_wait(driver, {"right": over(truth, key, -(kb.actuation_mm + past) / 1000)})
        events = run(driver, 0.3)
        assert driver._world.key_down[key.index]
        downs.append(sum(e.down for e in events))
        move_tips_and_wait(driver, {"right": over(truth, key, 0.004)})
        run(driver, 0.2)
    assert downs == [1, 1, 1]
