"""The closed-loop start: the fingertip the camera sees, against the one the robot's model expects."""
import numpy as np

from typist.closed_loop import correct_start, fingertip_offsets
from typist.drivers.sim_appearance import Unknowns
from typist.keyboard import builtin_keyboard, reference_keys
from typist.motion import HOVER_M, move_tips_and_wait
from typist.robot_model import ARMS


def test_a_known_offset_is_measured_and_corrected(sim):
    """Two shoulder joints a little off their zero (the encoders cannot show it) put each fingertip a
    few millimetres from where the robot believes it is; the camera (exact here) sees the offset, and
    servoing on it puts the tips over the keys. One view cannot tell a fingertip lower than believed
    from one further away: what is left is that parallax, about half the height error."""
    kb = builtin_keyboard("B")
    driver, truth = sim(kb, seed=3)
    world = driver._world
    keys = dict(zip(ARMS, (truth.key_centre(k.index) for k in reference_keys(kb))))
    hover = {arm: keys[arm] + [0, 0, HOVER_M] for arm in ARMS}
    move_tips_and_wait(driver, hover)
    assert all(np.linalg.norm(off) < 0.0005 for off in fingertip_offsets(driver).values())
    world.unknowns = Unknowns(0.0, (("l_arm_sh_p1", np.radians(0.5)), ("r_arm_el_y", np.radians(-0.6))))
    move_tips_and_wait(driver, {arm: hover[arm] + [0, 0, 0.002] for arm in ARMS})
    move_tips_and_wait(driver, hover)
    before = {arm: np.linalg.norm(world.true_tips()[arm][:2] - keys[arm][:2]) for arm in ARMS}
    low = {arm: abs(world.true_tips()[arm][2] - driver.tip_positions(pressing=True)[arm][2]) for arm in ARMS}
    assert min(before.values()) > 0.0025, before            # truly a few mm off
    correct_start(driver, hover)
    for arm in ARMS:
        after = np.linalg.norm(world.true_tips()[arm][:2] - keys[arm][:2])
        assert after < min(before[arm] / 2, 0.6 * low[arm] + 0.0008), (arm, before[arm], after, low[arm])
