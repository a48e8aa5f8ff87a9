"""`typist/ReferenceKeys-v0`: the paper's Gymnasium environment (Section 3.5, Table 1).

An episode: a seeded keyboard at a seeded pose (and, with randomisation, a seeded look); the detector
finds it in the head camera's frame with the arms at home, and Eq. 7 puts each fingertip 10 mm above
its start point ('A' for the left arm, 'L' for the right; `start="fit"`: typist's fit of the box;
`start="calibrated"`: the start `typist calibrate` gives its policy, camera self-calibration and
closed-loop correction included). Each step moves each arm up to 2 mm in x/y
and may press; a press is physical (the finger's force-limited actuator against spring-loaded keys),
and ends that arm's attempt whether or not a key registered. The episode terminates when both arms
have pressed and is truncated after 30 steps.

Actions (Eq. 6): Box(6) = [left x, left y, left press, right x, right y, right press]; x, y in [-1, 1]
(+x: to the robot's right, +y: away from the robot), scaled to `step_mm`; press in [0, 1], a press
when >= 0.5 with that fraction of the finger's force.

Observations, float32 in [0, 1] (learning.observation):
  "hddpg"  40x68, the CAE code of the learning frame times the ROI mask of the detector's boxes;
  "pixels" 40x68, the learning frame itself, grey (the paper's DDPG and DQL baselines);
  "fovea"  2x40x68, typist's: the camera's pixels around each fingertip;
  "fovea-fine" 2x40x68, the same at the camera's full resolution;
  "fovea-view" 3x40x68, "fovea" and the whole view ("pixels") after it;
  "fovea-scales" 4x40x68, "fovea" and "fovea-fine" after it;
  "fovea-seen" 2x40x68, "fovea" centred on the fingertip the camera sees.

What the policy sees comes only from the camera (and the detector/CAE on it). The simulator's ground
truth is used for the reward (Eq. 8, learning.reward) and `info` only (`critic_state`: the believed
fingertips against the true keys, for asymmetric critics; `teacher_state`: the true fingertips, for a
teacher's labels). The robot is driven through the
driver interface, plus the simulator's `jump_to` for the kinematic moves: training happens in simulation.
"""
from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from ..drivers.base import SafetyError
from ..drivers.robot_view import robot_view
from ..drivers.sim import SceneConfig, SimDriver, SimGroundTruth, SimWorld, driver_joints, sample_pose
from ..drivers.sim_appearance import KNOWN, PLAIN, sample_appearance, sample_unknowns
from ..keyboard import BUILTIN_NAMES, Keyboard, builtin_keyboard, load_keyboard, reference_keys
from ..kinematics import IKError
from ..motion import HOVER_M, plan_tips, press_once
from ..perception.cae import Encoder
from ..perception.detector import Detector
from ..perception.frames import BOX_SCALE, intrinsics, learning_frame
from ..perception.start_points import RULES, start_points
from ..robot_model import ARMS
from .actions import HIGH, LOW, STEP_MM, action_xy, base_move, presses
from .observation import OBSERVATIONS, controller_state, observation_shape, observe, travel_state
from .reward import TOGETHER, UNIT_M, eq8

MAX_STEPS = 30
START_PATH_SPACING_M = 0.03
# `calibrated`: the start `typist calibrate` gives its policy (calibrate.aim_reference_presses: the
# camera self-calibrated, the table touched, the keyboard outlined, the start corrected in closed
# loop), in scenes with the unknowns it measures (table height, joint zero offsets) when randomised.
STARTS = (*RULES, "calibrated")


class ReferenceKeysEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, keyboards: list[str] | str | None = None, keyboard_file: str | Path | None = None,
                 observation: str = "hddpg", randomize: bool = True, yaw_range_deg: float = 5.0,
                 start: str = "eq7", max_steps: int = MAX_STEPS, step_mm: float = STEP_MM,
                 render_mode: str | None = None, detector: Detector | None = None, encoder: Encoder | None = None,
                 together_bonus: float = TOGETHER, reward_min_mm: float = 1.0, reward_per_arm: bool = False):
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}, not '{observation}'")
        if start not in STARTS:
            raise ValueError(f"start must be one of {', '.join(STARTS)}, not '{start}'")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not '{render_mode}'")
        if keyboard_file is not None:
            self.keyboards = {str(keyboard_file): load_keyboard(keyboard_file)}
        else:
            names = [keyboards] if isinstance(keyboards, str) else list(keyboards or BUILTIN_NAMES)
            self.keyboards = {n: builtin_keyboard(n) for n in names}
        for kb in self.keyboards.values():
            reference_keys(kb)
        self.observation_kind = observation
        self.randomize = randomize
        self.config = SceneConfig(yaw_range_deg=yaw_range_deg)
        self.start_rule = start
        self.max_steps = max_steps
        self.step_m = step_mm / 1000
        self.together_bonus = together_bonus      # Eq. 8's "+1" (the paper's); an experiment's setting
        self.reward_min_cm = reward_min_mm / 10   # Eq. 8's clamp (typist's 1 mm); an experiment's setting
        self.reward_per_arm = reward_per_arm      # both arms' terms summed (eq8's per_arm); an experiment's
        self.render_mode = render_mode
        self.detector = detector or Detector.load()
        self.encoder = encoder if encoder is not None or observation != "hddpg" else Encoder.load()
        self.observation_space = gym.spaces.Box(0.0, 1.0, observation_shape(observation), np.float32)
        self.action_space = gym.spaces.Box(LOW, HIGH)
        self._worlds: dict[str, tuple[SimWorld, SimDriver, SimGroundTruth]] = {}
        self._homes: dict[str, dict[str, float]] = {}
        self._last_start: tuple | None = None      # the last calibrated start, for options["reuse_start"]
        self.driver: SimDriver | None = None

    # -- episode --------------------------------------------------------------------------------
    def _scene(self, label: str) -> tuple[SimWorld, SimDriver, SimGroundTruth]:
        if label not in self._worlds:
            kb = self.keyboards[label]
            world = SimWorld(kb, sample_pose(kb, 0, self.config), config=self.config)
            self._worlds[label] = (world, SimDriver(world), SimGroundTruth(world))
        return self._worlds[label]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        info = self.reset_world(seed=seed, options=options)
        return self._observe(), info

    def reset_world(self, *, seed: int | None = None, options: dict | None = None) -> dict:
        """`reset` without the observation (`BatchedReferenceKeys` observes its environments together)."""
        super().reset(seed=seed)
        rng = self.np_random
        labels = list(self.keyboards)
        self.label = labels[int(rng.integers(len(labels)))] if len(labels) > 1 else labels[0]
        if options and options.get("keyboard") is not None:     # evaluations ask for each keyboard in turn
            if options["keyboard"] not in self.keyboards:
                raise ValueError(f"keyboard '{options['keyboard']}' is not one of this environment's")
            self.label = options["keyboard"]
        self.keyboard: Keyboard = self.keyboards[self.label]
        world, self.driver, self._truth = self._scene(self.label)
        self._world = world
        pose = sample_pose(self.keyboard, int(rng.integers(2**31)), self.config)
        look = sample_appearance(rng) if self.randomize else PLAIN
        unknowns = None         # the box starts' scenes keep the world's (none: the table and joints as drawn)
        if self.start_rule == "calibrated":
            unknowns = sample_unknowns(rng, driver_joints(self.driver.model)) if self.randomize else KNOWN
        world.set_pose(pose, unknowns)
        world.apply_appearance(look)
        d = self.driver
        self._home = self._homes.setdefault(self.label, d.ik.home().q)
        for arm in ARMS:
            d.release(arm)
        d.jump_to(self._home)
        d.keystrokes()
        if self.start_rule == "calibrated":
            self._calibrated_start(seed, bool(options and options.get("reuse_start")))
        else:
            self._box_start()
        self._steps = 0
        self._done = {arm: False for arm in ARMS}
        self._pressed: dict[str, str | None] = {arm: None for arm in ARMS}
        self._error_mm: dict[str, float | None] = {arm: None for arm in ARMS}
        self._keys: list[str] = []
        ref = reference_keys(self.keyboard)
        self._ref = {arm: self._truth.key_centre(k.index) for arm, k in zip(ARMS, ref)}
        start_err = {arm: float(np.linalg.norm(self._tips[arm][:2] - self._ref[arm][:2]) * 1000) for arm in ARMS}
        self._start_tips = dict(self._tips)
        return {"keyboard": self.label, "start_error_mm": start_err, "critic_state": self._critic_state(),
                "teacher_state": self._teacher_state(), "controller_state": self._controller_state_vector(),
                "travel_state": travel_state(self._tips, self._start_tips)}

    def _calibrated_start(self, seed: int | None, reuse: bool) -> None:
        """The start of `typist calibrate`; with `reuse` (options["reuse_start"]), the one the last reset
        of this same scene computed, without calibrating again (a second agent on the same scenes: the
        trainer's ceiling beside its test). Calibration takes seconds; the scene is the same either way."""
        d = self.driver
        scene = (seed, self.label)
        if reuse:
            if seed is None or self._last_start is None or self._last_start[0] != scene:
                raise ValueError("reuse_start: the last reset was not of this seed and keyboard")
            _, q, tips, correction, d.table_z = self._last_start
            d.camera_correction = correction.copy()
            self._q, self._tips = dict(q), dict(tips)
            d.jump_to(self._q)
            return
        self._aim_calibrated()
        self._last_start = (scene, dict(self._q), dict(self._tips), d.camera_correction.copy(), d.table_z)

    def _aim_calibrated(self) -> None:
        from ..calibrate import aim_reference_presses
        from ..camera_calibration import CameraCalibrationError
        from ..perception.keyboard_detector import DetectionError
        d = self.driver
        # What the robot believes before it measures: the camera and the table as drawn.
        d.camera_correction, d.table_z = np.eye(4), d.model.table_z
        try:
            # Through the robot's view (drivers.robot_view): no handle on the simulator's world.
            aim = aim_reference_presses(robot_view(d), self.keyboard, "hybrid", save_camera=False,
                                        move=self._jump_tips)
        except (CameraCalibrationError, DetectionError, IKError):
            d.jump_to(self._home)       # calibration would have stopped here: start from home, the episode shows it
            self._q, self._tips = self._home, d.ik.tip_positions(self._home)
            return
        q = d.joint_positions()
        self._tips = {arm: np.asarray(aim.tips[arm], float) for arm in ARMS}
        self._q = {**self._home, **{name: q[name] for name in self._home}}

    def _jump_tips(self, robot, tips: dict[str, np.ndarray]) -> None:
        """The fingertips to `tips` at once, by IK along the straight path from where they are (the
        simulator's shortcut for the camera calibration's poses, as for the moves of an episode)."""
        self.driver.jump_to(plan_tips(robot, tips, spacing=START_PATH_SPACING_M)[-1])

    def _box_start(self) -> None:
        d = self.driver
        # The robot's view with its arms out of the way -> keyboard box -> start points (Eq. 7).
        boxes, _ = self.detector.predict_batch(learning_frame(d)[None])
        box = boxes[0, 0] * BOX_SCALE
        starts = start_points(box, self.keyboard, d.camera_pose(), intrinsics(d.model.camera),
                              d.model.table_z, self.start_rule)
        self._tips = {arm: starts[arm] + np.array([0.0, 0.0, HOVER_M]) for arm in ARMS}
        try:
            # IK along the straight path from home (one far jump can land on a poor solution branch;
            # the arm jumps there, so a few waypoints are enough to stay on the right one).
            self._q = {**self._home, **plan_tips(d, self._tips, spacing=START_PATH_SPACING_M)[-1]}
        except IKError:     # a wild detection: start from home instead, the episode will show it
            self._q, self._tips = self._home, d.ik.tip_positions(self._home)
        d.jump_to(self._q)

    def step(self, action):
        reward, terminated, truncated, info = self.step_world(action)
        return self._observe(), reward, terminated, truncated, info

    def step_world(self, action) -> tuple[float, bool, bool, dict]:
        """`step` without the observation (`BatchedReferenceKeys` observes its environments together)."""
        if self.driver is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, np.float32).reshape(6), self.action_space.low, self.action_space.high)
        d = self.driver
        self._steps += 1
        # Moves: +x to the robot's right (base -y), +y away from it (base +x).
        goals = dict(self._tips)
        for i, arm in enumerate(ARMS):
            if not self._done[arm]:
                goals[arm] = self._tips[arm] + base_move(a, i, self.step_m)
        if any(not np.allclose(goals[arm], self._tips[arm]) for arm in ARMS):
            try:
                q = d.ik.solve_or_raise(goals, self._q).q
                d.jump_to(q)
                self._q, self._tips = q, goals
            except (IKError, SafetyError):
                pass                # out of reach or outside the workspace box: the arms stay
        # Presses, left then right; each ends that arm's attempt.
        dist_cm: dict[str, float | None] = {arm: None for arm in ARMS}
        act = self.keyboard.actuation_mm / 1000
        for i, arm in enumerate(ARMS):
            if self._done[arm] or not presses(a, i):
                continue
            result = press_once(d, arm, act, force_fraction=float(a[3 * i + 2]))
            self._done[arm] = True
            self._keys += [ev.name for ev in result.events if ev.down]
            if result.event is not None:
                self._pressed[arm] = result.event.name
                # Where the fingertip truly was (the reward is the simulator's to give).
                err = float(np.linalg.norm(self._truth.tip_at(result.event, arm)[:2] - self._ref[arm][:2]))
                self._error_mm[arm] = err * 1000
                dist_cm[arm] = err / UNIT_M
        reward = eq8(dist_cm["left"], dist_cm["right"], self.together_bonus, self.reward_min_cm, self.reward_per_arm)
        terminated = all(self._done.values())
        truncated = not terminated and self._steps >= self.max_steps
        return reward, terminated, truncated, self._info()

    def _info(self) -> dict:
        success = self._pressed == {"left": "a", "right": "l"} and sorted(self._keys) == ["a", "l"]
        return {"keyboard": self.label, "pressed": dict(self._pressed), "press_error_mm": dict(self._error_mm),
                "keys": list(self._keys), "success": success, "steps": self._steps, "critic_state": self._critic_state(),
                "teacher_state": self._teacher_state(), "controller_state": self._controller_state_vector(),
                "travel_state": travel_state(self._tips, self._start_tips)}

    def _controller_state_vector(self) -> np.ndarray:
        return controller_state([arm for arm in ARMS if self._done[arm]], self._steps, self.max_steps)

    def _critic_state(self) -> np.ndarray:
        """Ground truth for a training-time critic only (asymmetric actor-critic): per arm, the fingertip's
        offset from its true key in the action's axes (cm) and whether the arm has pressed."""
        return self._offsets_state(self._tips)

    def _teacher_state(self) -> np.ndarray:
        """Ground truth for a privileged teacher (training only): as `_critic_state`, but from where each
        fingertip truly is (the physics) rather than where the robot believes it is, so that a teacher's
        "move by this much" also undoes the encoders' zero offsets, which the believed tips leave in."""
        return self._offsets_state(self._world.true_tips())

    def _offsets_state(self, tips: dict[str, np.ndarray]) -> np.ndarray:
        """Per arm: `tips`' offset from the true key in the action's axes (cm), then whether it pressed."""
        out = []
        for arm in ARMS:
            out += [*action_xy((tips[arm][:2] - self._ref[arm][:2]) / UNIT_M), float(self._done[arm])]
        return np.array(out, np.float32)

    def views_around_start(self, count: int, radius_mm: float, rng: np.random.Generator) -> list[tuple]:
        """Training only (a teacher's labels, before the episode's first step): `count` states seen with
        both fingertips displaced from the start at random (a direction uniform, a distance uniform up to
        `radius_mm`: as many within a millimetre as beyond three, where the last millimetre is decided),
        each with its teacher state; the arms are back at the start afterwards. One calibrated start
        (seconds of simulated calibration) then labels many nearby states (milliseconds each)."""
        d, out = self.driver, []
        start_q, start_tips = self._q, dict(self._tips)
        for _ in range(count):
            goals = {}
            for arm in ARMS:
                r, phi = radius_mm / 1000 * rng.random(), rng.uniform(0, 2 * np.pi)
                goals[arm] = start_tips[arm] + np.array([r * np.cos(phi), r * np.sin(phi), 0.0])
            try:
                q = d.ik.solve_or_raise(goals, start_q).q
                d.jump_to(q)
            except (IKError, SafetyError):
                continue
            self._q, self._tips = q, goals
            out.append((self._observe(), self._teacher_state()))
        d.jump_to(start_q)
        self._q, self._tips = start_q, start_tips
        return out

    # -- what the robot sees --------------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        return observe(self.driver, self.observation_kind, self.detector, self.encoder)

    def render(self):
        if self.render_mode == "rgb_array" and self.driver is not None:
            return self.driver.render_overview()
        return None

    def close(self):
        for world, _, _ in self._worlds.values():
            world.close()
        self._worlds = {}
        self.driver = None
