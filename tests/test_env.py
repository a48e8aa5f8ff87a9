"""typist/ReferenceKeys-v0: the Gymnasium contract, the paper's episode rules and an honest observation."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import typist.learning  # noqa: F401  (registers the environment)
from typist.learning.config import load_config
from typist.learning.env import ReferenceKeysEnv
from typist.learning.reference_policies import TrueKeyPolicy
from typist.learning.reward import eq8
from typist.learning.train import make_env
from typist.learning.wrappers import DiscreteActions


class Tripwire:
    """Stands in for the simulator's ground truth: any use of it fails the test."""

    def __init__(self, who: str):
        self.who = who

    def __getattr__(self, name):
        raise AssertionError(f"{self.who} read the simulator's ground truth ({name})")


@pytest.fixture(scope="module")
def env():
    e = gym.make("typist/ReferenceKeys-v0", keyboards=["E", "A"], observation="hddpg")
    yield e
    e.close()


def test_check_env_passes(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_rgb_array_render_shows_the_scene():
    env = gym.make("typist/ReferenceKeys-v0", keyboards="E", render_mode="rgb_array").unwrapped
    try:
        check_env(env)
        env.reset(seed=0)
        image = env.render()
        assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8 and image.std() > 10
    finally:
        env.close()


def test_spaces_follow_the_paper(env):
    assert env.observation_space.shape == (40, 68) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (6,)
    assert env.action_space.low.tolist() == [-1, -1, 0, -1, -1, 0]
    assert env.action_space.high.tolist() == [1] * 6


def test_a_step_moves_each_fingertip_at_most_two_millimetres(env):
    _, info = env.reset(seed=3)
    assert info["travel_state"].tolist() == [0.0] * 4        # nothing walked yet
    inner = env.unwrapped
    before = {arm: tip.copy() for arm, tip in inner._tips.items()}
    _, _, _, _, info = env.step(np.array([1, -1, 0, -1, 1, 0], np.float32))
    measured = inner.driver.tip_positions()
    for arm in ("left", "right"):
        moved = measured[arm] - before[arm]
        assert np.abs(moved[:2]).max() == pytest.approx(0.002, abs=2e-4)
        assert abs(moved[2]) < 3e-4
    # The travel a student may take: the commanded step, in the action's axes, over 60 mm.
    np.testing.assert_allclose(info["travel_state"], np.array([1, -1, -1, 1]) * 2 / 60, atol=1e-6)


def test_true_key_policy_presses_a_and_l_and_earns_the_both_arms_reward(env):
    env.reset(seed=5)
    policy = TrueKeyPolicy(env)
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(policy())
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["pressed"] == {"left": "a", "right": "l"} and info["success"]
    err = info["press_error_mm"]
    assert reward == pytest.approx(eq8(err["left"] / 10, err["right"] / 10)) and reward > 1
    assert max(err.values()) < 2.0


def test_the_both_arms_bonus_reaches_the_reward():
    """`together_bonus` (a training config's setting) is what the environment pays for pressing together."""
    rewards = {}
    for bonus in (1.0, 0.0):
        env = make_env({**load_config("hddpg"), "start": "fit", "together_bonus": bonus}, keyboards="C")
        env.reset(seed=5)
        _, rewards[bonus], terminated, _, info = env.step(np.array([0, 0, 1, 0, 0, 1], np.float32))
        assert terminated and all(e is not None for e in info["press_error_mm"].values()), info
        env.close()
    assert rewards[1.0] - rewards[0.0] == pytest.approx(1.0)


def test_pressing_nothing_truncates_after_30_steps(env):
    env.reset(seed=1)
    for i in range(30):
        _, reward, terminated, truncated, info = env.step(np.zeros(6, np.float32))
        assert reward == 0 and not terminated
        assert truncated == (i == 29)
    assert info["pressed"] == {"left": None, "right": None} and not info["success"]


def test_a_press_ends_that_arms_attempt_even_off_the_keys(env):
    env.reset(seed=2)
    # Walk the left finger 58 mm towards the robot, off the keyboard's front edge, then press.
    for _ in range(29):
        env.step(np.array([0, -1, 0, 0, 0, 0], np.float32))
    _, reward, terminated, truncated, info = env.step(np.array([0, 0, 1, 0, 0, 0], np.float32))
    inner = env.unwrapped
    front = inner._truth.case_corners()[:2]           # front-left, front-right corners at the table
    assert inner._tips["left"][0] < front[:, 0].max() + 0.005, "precondition: the finger is off the keys"
    assert info["pressed"]["left"] is None and reward == 0 and info["keys"] == []
    assert env.unwrapped._done["left"] and not env.unwrapped._done["right"]
    assert info["controller_state"].tolist() == [1.0, 0.0, 1.0]   # what the controller knows: left pressed, 30/30 steps


def test_observation_never_touches_the_ground_truth(env):
    env.reset(seed=4)
    inner = env.unwrapped
    saved, inner._truth = inner._truth, Tripwire("the observation")
    try:
        obs = inner._observe()
    finally:
        inner._truth = saved
    assert obs.shape == (40, 68) and 0 <= obs.min() and obs.max() <= 1 and obs.any()


def test_pixels_observation_and_discrete_actions():
    env = DiscreteActions(ReferenceKeysEnv(keyboards="E", observation="pixels", randomize=False))
    try:
        obs, info = env.reset(seed=0)
        assert obs.shape == (40, 68) and obs.dtype == np.float32 and 0.05 < obs.mean() < 0.95
        assert info["start_error_mm"]["left"] < 40
        obs2, reward, *_ = env.step(6 * 2 + 2)          # both arms +x
        assert not np.array_equal(obs, obs2)             # the arms moved in the picture
        assert env.action_space.n == 36
    finally:
        env.close()


def test_same_seed_same_episode():
    a = ReferenceKeysEnv(keyboards="E")
    b = ReferenceKeysEnv(keyboards="E")
    try:
        oa, ia = a.reset(seed=11)
        ob, ib = b.reset(seed=11)
        arrays = ("critic_state", "teacher_state", "controller_state", "travel_state")
        assert np.array_equal(oa, ob) and all(np.array_equal(ia.pop(k), ib.pop(k)) for k in arrays)
        assert ia == ib
        act = np.array([0.3, -0.2, 0, 0.1, 0.5, 0], np.float32)
        assert np.array_equal(a.step(act)[0], b.step(act)[0])
    finally:
        a.close()
        b.close()


def test_a_batched_vector_env_sees_and_scores_what_its_environments_alone_do():
    """Two environments in one process, observed as one batch through the detector and the CAE, give
    each step the states, rewards and ends the same two stepped alone give, and reset on the step after
    an end (gymnasium's next-step autoreset)."""
    from typist.learning.batched_env import BatchedReferenceKeys
    batched = BatchedReferenceKeys(2, keyboards=["E", "A"])
    alone = [ReferenceKeysEnv(keyboards=["E", "A"]) for _ in range(2)]
    try:
        obs, infos = batched.reset(seed=21)
        assert obs.shape == (2, 40, 68) and batched.observation_space.shape == (2, 40, 68)
        for i, env in enumerate(alone):
            o, info = env.reset(seed=21 + i)
            assert np.allclose(obs[i], o, atol=1e-5) and infos["keyboard"][i] == info["keyboard"]
        assert not np.allclose(obs[0], obs[1], atol=1e-3)     # two different scenes
        policies = [TrueKeyPolicy(env) for env in batched.envs]
        ends, resets = 0, 0
        for _ in range(40):
            actions = np.stack([policy() for policy in policies])
            ended = batched.resetting
            obs, rewards, term, trunc, infos = batched.step(actions)
            for i, env in enumerate(alone):
                if ended[i]:
                    o, _ = env.reset()          # the batched one reset its environment on this step
                    r, te, tr = 0.0, False, False
                    resets += 1
                else:
                    o, r, te, tr, _ = env.step(actions[i])
                assert np.allclose(obs[i], o, atol=1e-5) and rewards[i] == r and (term[i], trunc[i]) == (te, tr)
                ends += te or tr
        assert ends >= 2 and resets >= 2 and (rewards >= 0).all()
    finally:
        batched.close()
        for env in alone:
            env.close()


def test_the_calibrated_start_is_the_one_typist_calibrate_gives():
    """`start="calibrated"` runs calibration's own aiming (camera self-calibration, table by touch,
    keyboard outline, closed-loop start) on a randomised scene with its unknowns, from the robot's
    senses alone: the ground truth is cut off while it runs, and the start lands within a few mm."""
    env = ReferenceKeysEnv(keyboards="E", start="calibrated", randomize=True)
    try:
        env.reset(seed=1)           # builds the scene
        world, driver, _ = env._worlds["E"]
        aimed = env._aim_calibrated

        def guarded():
            saved, env._truth = env._truth, Tripwire("the start")
            try:
                aimed()
            finally:
                env._truth = saved
        env._aim_calibrated = guarded
        obs, info = env.reset(seed=2)
        assert world.unknowns.offsets and world.unknowns.table_dz_m != 0.0     # a scene with unknowns
        assert max(info["start_error_mm"].values()) < 6.0
        assert not np.allclose(driver.camera_correction, np.eye(4))             # it measured the camera
        _, reward, terminated, _, step = env.step(np.array([0, 0, 1, 0, 0, 1], np.float32))
        assert terminated and step["pressed"] == {"left": "a", "right": "l"}
    finally:
        env.close()


def test_a_reused_calibrated_start_is_the_one_the_last_reset_of_that_scene_computed():
    """options["reuse_start"] (the trainer's ceiling after its test episode) starts the same scene from
    the calibrated start its last reset computed, without calibrating again; another scene is refused."""
    env = ReferenceKeysEnv(keyboards="C", start="calibrated", randomize=True, observation="pixels")
    try:
        obs, first = env.reset(seed=5)
        correction = env.driver.camera_correction.copy()
        env.step(np.array([0.7, -0.4, 0, -0.2, 0.9, 0], np.float32))       # the arms move away
        env._aim_calibrated = lambda: pytest.fail("calibrated again")
        again_obs, again = env.reset(seed=5, options={"reuse_start": True})
        for key in ("critic_state", "teacher_state"):
            np.testing.assert_allclose(again[key], first[key], atol=1e-5)
        assert again["start_error_mm"] == pytest.approx(first["start_error_mm"], abs=1e-3)
        assert np.array_equal(env.driver.camera_correction, correction)
        assert np.abs(again_obs.astype(float) - obs).mean() < 0.02       # the same view, up to the looks' noise
        with pytest.raises(ValueError, match="reuse_start"):
            env.reset(seed=6, options={"reuse_start": True})
    finally:
        env.close()


def test_the_teachers_state_is_where_the_fingertips_truly_are():
    """A teacher moving by `teacher_state` (the true fingertips) presses at the keys' centres; the
    believed fingertips (`critic_state`) carry the encoders' zero offsets, which moving by them leaves in."""
    from typist.learning.distill import teacher_action
    env = ReferenceKeysEnv(keyboards="A", start="calibrated", randomize=True, observation="fovea-fine")
    try:
        errors = {}
        for key in ("teacher_state", "critic_state"):
            obs, info = env.reset(seed=3)
            assert obs.shape == (2, 40, 68)
            for _ in range(4):
                obs, _, terminated, truncated, info = env.step(teacher_action(info[key], 2.0, 0.3))
                if terminated or truncated:
                    break
            errors[key] = max(info["press_error_mm"].values())
        assert errors["teacher_state"] < 0.3 < errors["critic_state"], errors
    finally:
        env.close()


def test_views_around_the_start_label_nearby_states_and_come_back():
    env = ReferenceKeysEnv(keyboards="B", start="fit", observation="fovea-fine", randomize=False)  # no sensor noise
    try:
        obs, info = env.reset(seed=4)
        views = env.views_around_start(6, 4.0, np.random.default_rng(0))
        assert len(views) == 6
        for seen, state in views:
            moved_mm = np.linalg.norm((state - info["teacher_state"]).reshape(2, 3)[:, :2] * 10, axis=1)
            assert 0.0 < moved_mm.max() <= 4.2 and not np.array_equal(seen, obs)
        # The arms are back at the start: the same image, the same offsets.
        assert np.array_equal(env._observe(), obs)
        np.testing.assert_allclose(env._teacher_state(), info["teacher_state"], atol=1e-5)
    finally:
        env.close()


def test_the_progress_reward_is_what_the_true_fingertips_closed_on_their_keys():
    """A training config's `progress_reward`: from the teacher's state (the physics' fingertips), per cm
    closed by each arm that had not pressed; the arm that pressed in an earlier step counts no more."""
    from typist.learning.train import progress_reward
    env = make_env({**load_config("hddpg"), "start": "fit"}, keyboards="C")
    _, info = env.reset(seed=5)
    policy = TrueKeyPolicy(env)
    _, _, _, _, after = env.step(policy() * np.array([1, 1, 0, 1, 1, 0], np.float32))     # move, no press
    closed = [np.hypot(*info["teacher_state"][3 * i:3 * i + 2]) - np.hypot(*after["teacher_state"][3 * i:3 * i + 2])
              for i in range(2)]
    assert sum(closed) > 0.1                # cm: both arms walked at their keys
    assert progress_reward(info["teacher_state"], after["teacher_state"], 2.0) == pytest.approx(2.0 * sum(closed))
    _, _, _, _, pressed = env.step(np.array([0, 0, 1, 0, 0, 0], np.float32))          # the left arm presses
    _, _, _, _, later = env.step(np.array([0, 0, 0, 1, 0, 0], np.float32))
    right = (np.hypot(*pressed["teacher_state"][3:5]) - np.hypot(*later["teacher_state"][3:5]))
    assert progress_reward(pressed["teacher_state"], later["teacher_state"], 1.0) == pytest.approx(right)
    env.close()
