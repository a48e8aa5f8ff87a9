"""The learning agents: Table 2's actor, replay, smoke training of every algorithm, model files, resume."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch

from typist.learning.config import ALGOS, ConfigError, load_config
from typist.learning.distill import teacher_action
from typist.learning.networks import Actor, Critic, QNetwork, controller_inputs, to_batch
from typist.learning.observation import FOVEAS, fovea_regions, observation_shape
from typist.learning.replay import ReplayBuffer
from typist.learning.train import EVAL_SEED_BASE, POLICY_KIND, is_demonstration, train
from typist.model_files import ModelFileError
from typist.policies import LearnedPolicy

# The smoke runs start from the learned box's fit (the calibrated start costs seconds a reset; its own
# test is in tests/test_env.py).
SMOKE = {"start": "fit", "max_steps": 4, "warmup_steps": 4, "batch_size": 8, "eval_every": 1000, "eval_per_keyboard": 1,
         "test_per_keyboard": 1, "checkpoint_every": 2, "episodes_per_iteration": 2, "updates_per_iteration": 5,
         "actor_warmup_updates": 2, "test_ceiling": False}


def smoke(tmp_path, algo):
    """A config file making `algo`'s training tiny (only the settings that algorithm has)."""
    path = tmp_path / f"smoke-{algo}.yaml"
    keys = load_config(algo)
    path.write_text("".join(f"{k}: {v}\n" for k, v in SMOKE.items() if k in keys))
    return path


@pytest.fixture
def smoke_config(tmp_path):
    return smoke(tmp_path, "hddpg")


def test_actor_layers_match_table_2():
    actor = Actor()
    x = torch.rand(2, 1, 40, 68)
    c1 = actor.trunk[1](actor.trunk[0](x))
    c2 = actor.trunk[3](actor.trunk[2](c1))
    assert c1.shape[-2:] == (18, 32) and c2.shape[-2:] == (7, 14)
    assert actor.trunk[0].kernel_size == (5, 5) and actor.trunk[0].stride == (2, 2) and actor.trunk[0].padding == (0, 0)
    assert actor.trunk[2].kernel_size == (5, 5) and actor.trunk[2].stride == (2, 2) and actor.trunk[2].padding == (0, 0)
    assert actor.trunk[4](c2).shape == (2, 98)
    assert actor.head.in_features == 98 and actor.head.out_features == 6
    out = actor(x * 50 - 25).reshape(2, 2, 3)      # squashing: x/y in [-1, 1], press in [0, 1]
    assert out[..., :2].abs().max() <= 1 and out[..., 2].min() >= 0 and out[..., 2].max() <= 1
    assert Critic()(to_batch(np.zeros((3, 40, 68))), torch.zeros(3, 6)).shape == (3,)
    assert QNetwork()(x).shape == (2, 36)


def test_dql_tells_a_state_after_a_press_from_the_one_before():
    """DQL's defect (models/dql.md): the image after one arm's press looks like the image before it, so a
    Q-network on the image alone keeps choosing the joint action that pressed with that arm, and the
    other arm never presses. With the press state, the same image gives the other arm's press."""
    from typist.learning.dql import DQLAgent
    from typist.learning.wrappers import ARM_MOVES
    press = ARM_MOVES.index("press")
    left_press, right_press = press * len(ARM_MOVES), press          # (left press, right stay), (stay, press)
    obs = np.full((64, 40, 68), 0.5, np.float32)                     # one image, whatever has been pressed
    results = {}
    for press_state in (False, True):
        cfg = {**load_config("dql"), "press_state": press_state, "time_state": False, "tau": 1.0, "critic_lr": 0.003}
        agent = DQLAgent(cfg, seed=0)
        rng = np.random.default_rng(0)
        for _ in range(300):
            flags = rng.integers(0, 2, 64).astype(np.float32)        # left done or not; right not yet
            extra = np.stack([flags, np.zeros(64, np.float32), np.full(64, 0.1, np.float32)], 1)
            best = np.where(flags == 1.0, right_press, left_press)
            actions = np.where(rng.random(64) < 0.5, best, rng.integers(0, 36, 64))
            batch = {"obs": obs, "next_obs": obs, "actions": actions, "extra": extra, "next_extra": extra,
                     "rewards": np.where(actions == best, 10.0, 0.0).astype(np.float32),
                     "discounts": np.zeros(64, np.float32)}
            agent.update(batch)
        results[press_state] = [agent.act(obs[0], False, f) for f in ([0, 0, 0.1], [1, 0, 0.1])]
    assert results[True] == [left_press, right_press]
    assert results[False][0] == results[False][1]       # the image alone cannot tell them apart


def test_paper_hyperparameters_are_the_defaults():
    for algo in ("hddpg", "ddpg"):
        cfg = load_config(algo)
        assert (cfg["replay_size"], cfg["batch_size"], cfg["actor_lr"], cfg["critic_lr"], cfg["gamma"],
                cfg["max_steps"], cfg["channels"]) == (10000, 64, 0.0004, 0.002, 0.98, 30, 1)
        assert not cfg["twin_q"] and not cfg["asymmetric_critic"] and cfg["augment_shift"] == 0 and cfg["n_step"] == 1
        assert cfg["together_bonus"] == 1.0          # Eq. 8's "+1"
    assert load_config("hddpg")["observation"] == "hddpg" and load_config("ddpg")["observation"] == "pixels"
    assert load_config("dql")["agent"] == "dql"


def test_config_rejects_unknown_settings(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("actor_rate: 0.1\n")
    with pytest.raises(ConfigError, match="actor_rate"):
        load_config("hddpg", bad)
    with pytest.raises(ConfigError, match="unknown algorithm"):
        load_config("ppo")


def test_replay_n_step_returns_and_terminals():
    buf = ReplayBuffer(10, (6,), gamma=0.5, n_step=2)
    obs = [np.full((40, 68), i / 10, np.float32) for i in range(4)]
    a = np.zeros(6, np.float32)
    buf.add(obs[0], a, 1.0, obs[1], False, False)
    assert len(buf) == 0                                  # waits for its second reward
    buf.add(obs[1], a, 2.0, obs[2], False, False)
    buf.add(obs[2], a, 4.0, obs[3], True, True)           # terminal: flushes the window
    assert len(buf) == 3
    np.testing.assert_allclose(buf.rewards[:3], [1 + 0.5 * 2, 2 + 0.5 * 4, 4])
    np.testing.assert_allclose(buf.discounts[:3], [0.25, 0.0, 0.0])
    np.testing.assert_allclose(buf.next_obs[0] / 255, obs[2], atol=1 / 255)


@pytest.mark.parametrize("algo", ALGOS)
def test_smoke_training_saves_a_loadable_policy(algo, tmp_path):
    out = tmp_path / f"{algo}.pt"
    result = train(algo, 3, 0, out, config_file=smoke(tmp_path, algo), command="test", keyboards=("A",))
    assert result.episodes == 3 and len(result.evaluations) == 1
    # The shipped policy's test: other scenes than the held-out ones its pick was made on.
    assert result.test["scenes"] == 7 and result.test["seed_base"] != EVAL_SEED_BASE
    assert json.loads(torch.load(out, weights_only=True)["meta"]["test"]) == json.loads(json.dumps(result.test))
    assert [r["scenes"] for r in csv.DictReader(out.with_suffix(".test.csv").open())] == ["7"]
    rows = list(csv.DictReader(out.with_suffix(".csv").open()))
    assert [int(r["episode"]) for r in rows] == [1, 2, 3] and all(int(r["steps"]) <= 4 for r in rows)
    fits = out.with_suffix(".fit.csv")
    if load_config(algo)["agent"] == "distill":    # a DAgger student logs each iteration's fit
        fit = list(csv.DictReader(fits.open()))
        assert [(r["episode"], r["iteration"], r["updates"]) for r in fit] == [("2", "1", "5")]
        assert float(fit[0]["loss"]) > 0 and int(fit[0]["states"]) >= int(rows[0]["steps"]) + int(rows[1]["steps"])
    else:
        assert not fits.exists()
    data = torch.load(out, weights_only=True)           # weights only: nothing executable in the file
    assert data["kind"] == POLICY_KIND and data["meta"]["episodes"] == 3 and data["meta"]["seed"] == 0
    policy = LearnedPolicy(algo, out)
    obs = np.random.default_rng(0).random(observation_shape(policy.observation), dtype=np.float32)
    start = np.zeros(3, np.float32)                     # the controller's state: nothing pressed, no step used
    action = policy.act(obs, start)
    assert action.shape == (6,) and np.all(action >= [-1, -1, 0] * 2) and np.all(action <= [1, 1, 1] * 2)
    # The saved weights are the trained network's own: reload them into a fresh one.
    net = type(policy.net)(**{k: v for k, v in data["config"].items()
                              if k not in ("agent", "observation", "start", "max_steps", "full_press")})
    net.load_state_dict(data["state_dict"])
    x = to_batch(obs, getattr(net, "in_channels", 1))
    state = () if controller_inputs(net, start) is None else (controller_inputs(net, start),)
    with torch.no_grad():
        assert torch.equal(net(x, *state), policy.net(x, *state))


def test_the_test_figure_is_the_shipped_policy_on_scenes_nothing_picked_by(tmp_path, smoke_config):
    from typist.learning.reference_policies import TrueKeyAgent
    from typist.learning.train import TEST_SEED_BASE, evaluate, make_agent, make_env
    smoke_config.write_text(smoke_config.read_text() + "eval_every: 2\ntest_ceiling: true\n")
    out = tmp_path / "hddpg.pt"
    result = train("hddpg", 4, 0, out, config_file=smoke_config, keyboards=("A",))
    assert [e["episode"] for e in result.evaluations] == [2, 4] and result.test["episode"] == result.best["episode"]
    cfg = json.loads(torch.load(out, weights_only=True)["meta"]["config"])
    agent = make_agent(cfg, 0)
    agent.policy_module().load_state_dict(LearnedPolicy("hddpg", out).net.state_dict())
    again = evaluate(make_env(cfg), agent, 1, seed_base=TEST_SEED_BASE, episodes=True)
    assert {k: again[k] for k in ("success_rate", "mean_error_mm", "per_keyboard")} == \
        {k: result.test[k] for k in ("success_rate", "mean_error_mm", "per_keyboard")}
    assert {e["seed"] for e in again["episodes"]}.isdisjoint(range(EVAL_SEED_BASE, EVAL_SEED_BASE + 100))
    # Beside it, the true-key policy on the same scenes: their ceiling, and the policy where reachable.
    env = make_env(cfg)
    truth = evaluate(env, TrueKeyAgent(env), 1, seed_base=TEST_SEED_BASE, episodes=True)
    reachable = [a["success"] for a, t in zip(again["episodes"], truth["episodes"]) if t["success"]]
    assert result.test["ceiling"] == truth["success_rate"]
    assert result.test["success_where_reachable"] == (np.mean(reachable) if reachable else None)
    row = next(csv.DictReader(out.with_suffix(".test.csv").open()))
    assert float(row["ceiling"]) == pytest.approx(truth["success_rate"], abs=1e-4)


def test_the_trainers_ceiling_starts_where_the_test_episode_started_without_calibrating_again():
    """From calibrated starts the ceiling's episode of a scene reuses the start its test episode computed:
    one calibration per scene, and the same ceiling as the true-key policy calibrating on its own."""
    from typist.learning.reference_policies import TrueKeyAgent
    from typist.learning.train import TEST_SEED_BASE, evaluate, evaluate_with_ceiling, make_agent, make_env
    cfg = {**load_config("hddpg"), "observation": "pixels", "randomize": True}
    env, agent = make_env(cfg, ["D"]), make_agent(cfg, 0)
    aims, aim = [], env._aim_calibrated
    env._aim_calibrated = lambda: (aims.append(1), aim())
    try:
        on_test, truth = evaluate_with_ceiling(env, agent, 2, keyboards=("D",), seed_base=TEST_SEED_BASE)
        assert len(aims) == 2 and [e["seed"] for e in truth["episodes"]] == [e["seed"] for e in on_test["episodes"]]
        alone = evaluate(env, TrueKeyAgent(env), 2, keyboards=("D",), seed_base=TEST_SEED_BASE, episodes=True)
        assert len(aims) == 4
        assert [e["success"] for e in truth["episodes"]] == [e["success"] for e in alone["episodes"]]
        for reused, fresh in zip(truth["episodes"], alone["episodes"]):
            assert reused["start_error_mm"] == pytest.approx(fresh["start_error_mm"], abs=1e-3)
    finally:
        env.close()


def test_success_where_reachable_counts_only_the_scenes_the_true_key_policy_completes():
    from typist.learning.train import against_ceiling
    def rows(*successes):
        return {"success_rate": float(np.mean(successes)),
                "episodes": [{"seed": 7 + i, "keyboard": "A", "success": s} for i, s in enumerate(successes)]}
    assert against_ceiling(rows(True, False, False, True), rows(True, True, False, False)) == \
        {"ceiling": 0.5, "success_where_reachable": 0.5}
    assert against_ceiling(rows(True, True), rows(False, False)) == {"ceiling": 0.0, "success_where_reachable": None}
    with pytest.raises(ValueError, match="same scenes"):
        against_ceiling(rows(True, True), rows(True))


def test_an_offset_student_runs_as_it_trained(tmp_path):
    from typist.learning.distill import offset_action
    config = smoke(tmp_path, "fovea")
    config.write_text(config.read_text() + "offset_range_mm: 16.0\n")
    out = tmp_path / "fovea.pt"
    train("fovea", 2, 0, out, config_file=config, keyboards=("A",))
    policy = LearnedPolicy("fovea", out)
    assert policy.offset == {"offset_range_mm": 16.0, "step_mm": 2.0, "press_tolerance_mm": 2.5}
    obs = np.random.default_rng(1).random(observation_shape(policy.observation), dtype=np.float32)
    with torch.no_grad():
        raw = policy.net(to_batch(obs, policy.net.in_channels))[0].numpy()
    np.testing.assert_array_equal(policy.act(obs), offset_action(raw, 16.0, 2.0, 2.5))


def test_a_travel_student_takes_its_travel_beside_the_image(tmp_path):
    """The student with travel_input: trained, saved and run from its file, its travel since the start
    (info["travel_state"]) reaches its network and changes what it says."""
    from typist.learning.train import make_agent
    config = smoke(tmp_path, "fovea")
    config.write_text(config.read_text() + "offset_range_mm: 16.0\ntravel_input: true\n")
    out = tmp_path / "fovea.pt"
    train("fovea", 3, 0, out, config_file=config, command="test", keyboards=("A",))
    policy = LearnedPolicy("fovea", out)
    assert policy.net.extra_inputs == 4
    obs = np.random.default_rng(2).random(observation_shape(policy.observation), dtype=np.float32)
    here, walked = np.zeros(4, np.float32), np.array([0.5, -0.5, -0.5, 0.2], np.float32)
    with torch.no_grad():
        x = to_batch(obs, policy.net.in_channels)
        assert not torch.equal(policy.net(x, torch.as_tensor(here)), policy.net(x, torch.as_tensor(walked)))
    agent = make_agent(json.loads(torch.load(out, weights_only=True)["meta"]["config"]), 0)
    agent.policy_module().load_state_dict(policy.net.state_dict())
    for travel in (here, walked):
        np.testing.assert_array_equal(policy.act(obs, travel=travel), agent.act(obs, False, travel))
    with pytest.raises(ValueError, match="travel"):
        policy.act(obs)


def test_resume_continues_exactly(tmp_path, smoke_config):
    straight, split = tmp_path / "a" / "hddpg.pt", tmp_path / "b" / "hddpg.pt"
    train("hddpg", 4, 1, straight, config_file=smoke_config, keyboards=("A",))
    train("hddpg", 2, 1, split, config_file=smoke_config, keyboards=("A",))
    train("hddpg", 4, 1, split, resume=True, config_file=smoke_config, keyboards=("A",))

    def rewards(p):
        return [(r["episode"], r["reward"], r["steps"]) for r in csv.DictReader(p.with_suffix(".csv").open())]
    assert rewards(straight) == rewards(split)
    ckpt = [torch.load(p.with_suffix(".ckpt") / "state.pt", weights_only=True)["agent"]["actor"]
            for p in (straight, split)]
    assert all(torch.equal(ckpt[0][k], ckpt[1][k]) for k in ckpt[0])


def test_demonstrations_drive_their_episodes_and_fill_the_replay(tmp_path):
    assert [e for e in range(1, 13) if is_demonstration(e, 0.25)] == [4, 8, 12]
    assert not any(is_demonstration(e, 0.0) for e in range(1, 100))
    settings = {k: v for k, v in SMOKE.items() if k in load_config("hddpg")}
    config = tmp_path / "demo.yaml"
    config.write_text("".join(f"{k}: {v}\n" for k, v in {**settings, "max_steps": 12, "demo_fraction": 0.5,
                                                         "checkpoint_every": 4}.items()))
    out = tmp_path / "hddpg.pt"
    train("hddpg", 4, 0, out, config_file=config, keyboards=("A",))
    rows = list(csv.DictReader(out.with_suffix(".csv").open()))
    assert [r["demo"] for r in rows] == ["False", "True", "False", "True"]
    for r in rows[1::2]:        # the teacher walks from the start onto both keys, then presses them
        assert r["success"] == "True" and int(r["steps"]) > 1 and float(r["mean_error_mm"]) < 2.0
    replay = np.load(out.with_suffix(".ckpt") / "replay.npz")
    assert len(replay["rewards"]) == sum(int(r["steps"]) for r in rows)     # every step of every episode
    assert replay["rewards"].max() == pytest.approx(max(float(r["reward"]) for r in rows[1::2]), rel=1e-6)


def test_fovea_rl_starts_from_the_students_actor():
    from typist.learning.train import make_agent
    agent, student = make_agent(load_config("fovea-rl"), 0), LearnedPolicy("fovea")
    mine, theirs = agent.actor.state_dict(), student.net.state_dict()
    assert mine.keys() == theirs.keys() and all(torch.equal(mine[k], theirs[k]) for k in mine)
    obs = np.random.default_rng(1).random((2, 40, 68), dtype=np.float32)
    # The same decisions as the student (a press is yes/no at full force for both).
    np.testing.assert_allclose(agent.act(obs, explore=False), student.act(obs), atol=1e-6)


def test_missing_or_corrupt_policy_file_says_how_to_train(tmp_path):
    with pytest.raises(ModelFileError, match="typist train --algo hddpg"):
        LearnedPolicy("hddpg", tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match="typist train --algo hddpg"):
        LearnedPolicy("hddpg", bad)


def test_teacher_moves_onto_the_key_then_presses():
    # left arm 0.5 cm right of and 0.1 cm behind its key; right arm 1 mm off; neither has pressed
    a = teacher_action(np.array([0.5, -0.1, 0, 0.1, 0.0, 0], np.float32), step_mm=2.0, tolerance_mm=2.5)
    np.testing.assert_allclose(a, [-1, 0.5, 0, 0, 0, 1])
    done = teacher_action(np.array([0.0, 0.0, 1, 3.0, 0.0, 0], np.float32), 2.0, 2.5)
    np.testing.assert_allclose(done, [0, 0, 0, -1, 0, 0])     # an arm that pressed is left alone


def test_offset_student_acts_on_its_estimate_as_the_teacher_on_the_truth():
    from typist.learning.distill import offset_action, offset_label
    # 5 mm right of and 1 mm behind the key, over a 16 mm range: the label is the move's direction, scaled
    label = offset_label(np.array([0.5, -0.1, 0, 0.1, 0.0, 0], np.float32), range_mm=16.0, tolerance_mm=2.5)
    np.testing.assert_allclose(label, [-5 / 16, 1 / 16, 0, -1 / 16, 0, 1], rtol=1e-6)
    # The label is smooth through the press: 2.4 and 2.6 mm off differ by 0.2 mm in it, not a full step.
    near, far = (offset_label(np.array([d, 0, 0, d, 0, 0], np.float32), 16.0, 2.5) for d in (0.24, 0.26))
    assert abs(near[0] - far[0]) * 16 == pytest.approx(0.2, abs=1e-5) and (near[2], far[2]) == (1, 0)
    rng = np.random.default_rng(0)
    for _ in range(200):       # were the estimate the truth, the student would do exactly what its teacher does
        state = np.zeros(6, np.float32)
        state[[0, 1, 3, 4]] = rng.uniform(-4.5, 4.5, 4) * rng.choice([0.05, 1.0], 4)      # cm, up to 45 mm
        out = offset_label(state, 16.0, 2.5)
        np.testing.assert_allclose(offset_action(out, 16.0, 2.0, 2.5), teacher_action(state, 2.0, 2.5), atol=1e-6)


@pytest.mark.parametrize("kind", sorted(FOVEAS))
def test_fovea_is_the_camera_around_each_fingertip(sim, kind):
    from typist.drivers.base import Driver
    from typist.keyboard import builtin_keyboard
    from typist.learning.observation import observe
    from typist.perception.frames import project
    px = FOVEAS[kind]
    driver, _ = sim(builtin_keyboard("B"), seed=2)
    regions = fovea_regions(driver, px)
    tips = driver.tip_positions()
    for arm, (u0, v0, u1, v1) in regions.items():
        assert (u1 - u0, v1 - v0) == px
        u, v = project(tips[arm][None], driver.camera_pose(), driver.model.camera.intrinsics())[0]
        assert abs((u0 + u1) / 2 - u) <= 1 and abs((v0 + v1) / 2 - v) <= 1
        # The simulator renders only the region; it is the same image as a crop of the full frame.
        fast = driver.camera_region(regions[arm], px)
        np.testing.assert_array_equal(fast, Driver._hw_camera_region(driver, regions[arm], px)[0])
    assert observe(driver, kind).shape == observation_shape(kind) == (2, 40, 68)


def test_fovea_view_is_the_foveas_then_the_whole_view(sim):
    from typist.keyboard import builtin_keyboard
    from typist.learning.observation import observation_channels, observe
    driver, _ = sim(builtin_keyboard("C"), seed=4)       # plain looks: no sensor noise between the renders
    both = observe(driver, "fovea-view")
    assert both.shape == observation_shape("fovea-view") == (3, 40, 68)
    assert observation_channels("fovea-view") == 3
    np.testing.assert_array_equal(both[:2], observe(driver, "fovea"))
    np.testing.assert_array_equal(both[2], observe(driver, "pixels"))


def test_fovea_seen_is_centred_on_the_fingertip_the_camera_sees():
    from typist.learning.env import ReferenceKeysEnv
    from typist.learning.observation import SEEN_MARGIN_PX, fovea_regions, seen_shift
    from typist.perception.frames import project
    from typist.perception.markers import hue_of
    from typist.robot_model import ARMS
    env = ReferenceKeysEnv(observation="fovea-seen", randomize=True, start="eq7", keyboards=("A",))
    m, shifts = SEEN_MARGIN_PX, []
    for seed in (1, 5):          # the camera mounted off by enough to move the believed fingertip 10-14 mm
        obs, _ = env.reset(seed=900_000_000 + seed)
        assert obs.shape == observation_shape("fovea-seen") == (2, 40, 68)
        driver, hue = env.driver, hue_of(env.driver.model.tip_rgb)
        k = driver.model.camera.intrinsics()
        believed = project(np.array([driver.tip_positions()[a] for a in ARMS]), driver.camera_pose(), k)
        # Scoring only: where the fingertips truly appear, through the true camera.
        seen = project(np.array([env._world.true_tips()[a] for a in ARMS]), env._world.true_camera_pose(), k)
        for (u0, v0, u1, v1), want in zip(fovea_regions(driver).values(), seen - believed):
            wide = driver.camera_region((u0 - m, v0 - m, u1 + m, v1 + m), (u1 - u0 + 2 * m, v1 - v0 + 2 * m))
            shifts.append(seen_shift(wide, hue, m))
            np.testing.assert_allclose(shifts[-1], want, atol=1.5)
    assert min(np.hypot(*s) for s in shifts) > 6          # far enough off for the test to mean something
    env.close()
    assert seen_shift(np.full((128, 184, 3), 90, np.uint8), hue, m) == (0, 0)     # nothing of its colour


def test_fovea_scales_is_the_coarse_then_the_fine_foveas(sim):
    from typist.keyboard import builtin_keyboard
    from typist.learning.observation import observation_channels, observe
    driver, _ = sim(builtin_keyboard("C"), seed=4)
    both = observe(driver, "fovea-scales")
    assert both.shape == observation_shape("fovea-scales") == (4, 40, 68)
    assert observation_channels("fovea-scales") == 4
    np.testing.assert_array_equal(both[:2], observe(driver, "fovea"))
    np.testing.assert_array_equal(both[2:], observe(driver, "fovea-fine"))
    assert not np.array_equal(both[:2], both[2:])     # two scales, not one image twice
