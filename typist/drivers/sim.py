"""The PyBullet THORMANG3: robot, table and a keyboard of physical keys.

Every key is its own body on a prismatic joint with a return spring, damping and a hard stop at full
travel; it registers when its switch travels past the actuation point and releases below
`actuation - hysteresis`, like a real switch, debounced as keyboard firmware does. The finger's press
actuator is force-limited, so a key goes down only because the finger pushed it.

The arm joints follow the driver's speed-limited trajectories kinematically (the real arm's position
servos are stiff); the press actuator and the keys are simulated dynamically.

`SimWorld` owns the scene. `SimDriver` exposes only what the real robot could sense. The keyboard's
true pose and key positions are reachable only through `SimGroundTruth`, for scoring and labels.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..keyboard import Keyboard, keyboard_to_base_xy, reference_keys
from ..robot_model import ARMS, RobotModel, load_robot
from ._pybullet import p
from .base import Driver, DriverError, KeyEvent
from .sim_appearance import KNOWN, PLAIN, Appearance, Unknowns, degrade, sample_appearance, sample_unknowns

PHYSICS_DT = 1 / 240
SETTLE_TOL_RAD = 0.003         # a motion has arrived when every joint is this close to its goal ...
SETTLE_TIME_S = 1.0            # ... within this long after its trajectory ends, or it is stopped
SPRING_FORCE_N = 0.55          # a typical switch's force near actuation (MX-style 0.45-0.6 N)
KEY_RETURN_M_S = 0.1           # a key comes back up at most this fast (its stem slides in a housing): an
                               # undamped return servo kicked a key held mid-travel by a stiff finger
                               # (the real arm's, in the emulator) 1.4 mm in one step, across its hysteresis
                               # again and again (14 keystrokes from one held press; now 1)
KEY_MASS_KG = 0.004
KEY_GAP_M = 0.0015             # between neighbouring keycaps
CAP_THICKNESS_M = 0.006        # a keycap's; thinner where a low keyboard leaves no room (_cap_thickness)
KEY_COLOR = (0.16, 0.16, 0.18, 1)
PRESSED_COLOR = (0.1, 0.75, 0.3, 1)
EVENT_TIPS_KEPT = 256          # true fingertips kept for the latest key-downs (scoring needs the last few)
DEBOUNCE_S = 0.005             # keyboard firmware: a switch change is final for 5 ms (contact bounce), and a
                               # release counts once the switch has stayed open this long (see _scan_switches)
KEY_AT_REST_M = 1e-4           # a key this near its rest position, still, up and untouched, is not read
CASE_COLOR = (0.08, 0.08, 0.09, 1)
TABLE_COLOR = (0.78, 0.72, 0.62, 1)


@dataclass(frozen=True)
class ScenePose:
    """Keyboard case centre (m) and yaw (rad) in the robot's base frame."""
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class SceneConfig:
    table_z: float = -0.16               # table top in the base frame (m); the pelvis is 0.723 m up
    table_front_x: float = 0.02          # the table edge nearest the robot (it stands close)
    home_row_x: float = 0.30             # where the middle of 'A'-'L' lies on average
    jitter_x: float = 0.02               # +- m
    jitter_y: float = 0.03               # +- m
    yaw_range_deg: float = 5.0           # +- (the paper's range); up to 15 on request


def keyboard_to_base(pose: ScenePose, xy_mm: np.ndarray) -> np.ndarray:
    """Keyboard-frame points (mm; x right, y to the back) -> base-frame xy (m) at the scene's pose."""
    return keyboard_to_base_xy(xy_mm, pose.x, pose.y, pose.yaw)


def sample_pose(keyboard: Keyboard, seed: int, config: SceneConfig = SceneConfig()) -> ScenePose:
    """A seeded keyboard pose: the midpoint of 'A' and 'L' near `home_row_x` on the robot's
    midline, shifted and turned at random within the config's ranges."""
    if not 0 <= config.yaw_range_deg <= 15:
        raise ValueError("the keyboard yaw range must be within 0 to 15 degrees")
    rng = np.random.default_rng(seed)
    yaw = math.radians(rng.uniform(-config.yaw_range_deg, config.yaw_range_deg))
    a, l = reference_keys(keyboard)
    mid_kb = (np.array(a.center) + np.array(l.center)) / 2
    target = np.array([config.home_row_x + rng.uniform(-config.jitter_x, config.jitter_x),
                       rng.uniform(-config.jitter_y, config.jitter_y)])
    offset = keyboard_to_base(ScenePose(0.0, 0.0, yaw), mid_kb)[0]
    centre = target - offset
    return ScenePose(float(centre[0]), float(centre[1]), yaw)


class SimWorld:
    """A PyBullet world: the robot, a table and one keyboard at a given pose. `unknowns` are the
    scene's physical facts the robot is not told (the table's true height, joint zero offsets)."""

    def __init__(self, keyboard: Keyboard, pose: ScenePose, model: RobotModel | None = None,
                 config: SceneConfig = SceneConfig(), gui: bool = False, appearance: Appearance = PLAIN,
                 unknowns: Unknowns = KNOWN):
        self.model = model or load_robot()
        self.keyboard = keyboard
        self.config = config
        if gui and not os.environ.get("DISPLAY"):
            raise DriverError("--gui needs a display (DISPLAY is not set)")
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        self.gui = gui
        self._wall0 = None
        self.unknowns = unknowns
        self.faults = None       # injected faults (sim_faults.SimFaults), if any
        # Each key's top above or below the home row's: the keyboard's tilt (Unknowns.keyboard_tilt_deg).
        self._key_rise = key_rise(keyboard, unknowns.keyboard_tilt_deg)
        self._truth = _Truth(pose, keyboard, self.table_z, self._key_rise)
        self.steps = 0
        self._build()
        self._rest_state = None
        self.apply_appearance(appearance)

    @property
    def table_z(self) -> float:
        """The table top's true height in the base frame."""
        return self.config.table_z + self.unknowns.table_dz_m

    # Physics ------------------------------------------------------------------------------------
    def _build(self) -> None:
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(PHYSICS_DT, physicsClientId=c)
        z0 = self.model.base_height     # world z of the base frame (world origin on the floor)
        self.base_z = z0
        self.robot = p.loadURDF(str(self.model.urdf), [0, 0, z0], useFixedBase=True,
                                flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        self.joint_index = {}
        self.link_index = {}        # a link's index is that of the joint leading to it
        for i in range(p.getNumJoints(self.robot, physicsClientId=c)):
            info = p.getJointInfo(self.robot, i, physicsClientId=c)
            self.joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
            p.setJointMotorControl2(self.robot, i, p.VELOCITY_CONTROL, force=0, physicsClientId=c)
        cfg, truth = self.config, self._truth
        table_top = z0 + self.table_z
        half = [0.39, 0.6, 0.02]
        self._table_xy = (cfg.table_front_x + half[0], 0.0)
        self._table_half_z = half[2]
        self.table = self._box([*self._table_xy, table_top - half[2]], half, TABLE_COLOR)
        kb = self.keyboard
        height = kb.height_mm / 1000
        check_buildable(kb, self.unknowns.keyboard_tilt_deg)
        self._cap_m = _cap_thickness(kb, self._key_rise)
        case_h = max(_room(kb, self._key_rise) - self._cap_m, MIN_CASE_M)
        case_xy = keyboard_to_base(truth.pose, np.zeros(2))[0]
        self.case = self._box([case_xy[0], case_xy[1], table_top + case_h / 2],
                              [kb.case_size[1] / 2000, kb.case_size[0] / 2000, case_h / 2], CASE_COLOR,
                              yaw=truth.pose.yaw)
        self._case_z = table_top + case_h / 2
        self._key_z = table_top + height - self._cap_m / 2
        self.key_bodies = []
        centres = keyboard_to_base(truth.pose, np.array([k.center for k in kb.keys]))
        for key, xy, rise in zip(kb.keys, centres, self._key_rise):
            self.key_bodies.append(self._key_body(key, xy, self._key_z + rise))
        self._key_of_body = {body: i for i, body in enumerate(self.key_bodies)}
        self._keys_asleep()
        self.key_down = [False] * len(kb.keys)
        self.key_changed = [-1.0] * len(kb.keys)
        self._open_since: dict[int, float] = {}  # pressed keys back above their release point, since when
        self._keys_moving: set[int] = set()     # keys touched, or not back at rest since (_scan_switches)
        self.events: list[KeyEvent] = []
        self._event_tips: dict[KeyEvent, dict[str, np.ndarray]] = {}
        # Broken switches, set by injected faults (sim_faults): never register, stay down, register twice.
        self.dead_keys: set[int] = set()
        self.sticky_keys: set[int] = set()
        self.chatter_keys: set[int] = set()

    def set_pose(self, pose: ScenePose, unknowns: Unknowns | None = None) -> None:
        """Move the keyboard to a new pose with every body at rest, as just built (much faster than
        building a new scene, and as repeatable: the physics state is restored, not just moved);
        `unknowns` (if given) also move the table to its new true height."""
        c, kb = self.client, self.keyboard
        if self._rest_state is not None:
            p.restoreState(self._rest_state, physicsClientId=c)
        if unknowns is not None:
            if unknowns.keyboard_tilt_deg != self.unknowns.keyboard_tilt_deg:
                raise ValueError("a keyboard's tilt is the scene's as built: it does not change with set_pose")
            dz = unknowns.table_dz_m - self.unknowns.table_dz_m
            self.unknowns = unknowns
            self._case_z += dz
            self._key_z += dz
        p.resetBasePositionAndOrientation(self.table, [*self._table_xy, self.base_z + self.table_z - self._table_half_z],
                                          [0, 0, 0, 1], physicsClientId=c)
        self._place_keyboard(pose)
        for body in self.key_bodies:
            p.resetJointState(body, 0, 0.0, 0.0, physicsClientId=c)
        self._keys_asleep()
        for i in range(len(kb.keys)):
            if self.key_down[i]:
                p.changeVisualShape(self.key_bodies[i], 0, rgbaColor=self._key_rgba[i], physicsClientId=c)
        self.key_down = [False] * len(kb.keys)
        self.key_changed = [-1.0] * len(kb.keys)
        self._open_since = {}
        self._keys_moving = set()
        self.events = []
        self._event_tips = {}

    def bump_keyboard(self, dx: float, dy: float, dyaw: float) -> None:
        """Knock the keyboard: shift it by (dx, dy) m and turn it by `dyaw` rad about its centre, keys and
        all, mid-run (held keys stay where they are in their travel)."""
        old = self._truth.pose
        self._place_keyboard(ScenePose(old.x + dx, old.y + dy, old.yaw + dyaw))

    def _place_keyboard(self, pose: ScenePose) -> None:
        """The case and every key body at `pose` (the truth moves with them)."""
        c, kb = self.client, self.keyboard
        self._truth = _Truth(pose, kb, self.table_z, self._key_rise)
        case_xy = keyboard_to_base(pose, np.zeros(2))[0]
        p.resetBasePositionAndOrientation(self.case, [case_xy[0], case_xy[1], self._case_z],
                                          p.getQuaternionFromEuler([0, 0, pose.yaw]), physicsClientId=c)
        for key, body, xy, rise in zip(kb.keys, self.key_bodies, self._truth.key_centres, self._key_rise):
            yaw = pose.yaw + math.radians(key.angle_deg)
            p.resetBasePositionAndOrientation(body, [xy[0], xy[1], self._key_z + rise],
                                              p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)

    def mark_rest_state(self) -> None:
        """Remember the physics state now (the robot as its driver set it up, keys at rest) for set_pose."""
        self._rest_state = p.saveState(physicsClientId=self.client)

    def apply_appearance(self, appearance: Appearance) -> None:
        """Colours and light of the scene, and the camera's true mounting and sensor (see sim_appearance)."""
        c = self.client
        self.appearance = appearance
        self._noise = np.random.default_rng(appearance.seed)
        # A keyboard file's own colours (KLE's `c` per key, `backcolor` for the case) are the physical
        # keyboard's: they are kept; the rest comes from the scene's look.
        kb = self.keyboard
        self._key_rgba = [key.color or appearance.key_rgba or KEY_COLOR for key in kb.keys]
        p.changeVisualShape(self.table, -1, rgbaColor=appearance.table_rgba or TABLE_COLOR, physicsClientId=c)
        p.changeVisualShape(self.case, -1, rgbaColor=kb.case_color or appearance.case_rgba or CASE_COLOR,
                            physicsClientId=c)
        for i, body in enumerate(self.key_bodies):
            p.changeVisualShape(body, 0, rgbaColor=PRESSED_COLOR if self.key_down[i] else self._key_rgba[i],
                                physicsClientId=c)

    def _box(self, pos, half, color, yaw=0.0):
        c = self.client
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=color, physicsClientId=c)
        return p.createMultiBody(0, col, vis, pos, p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)

    def _key_body(self, key, xy, z) -> int:
        """One key: a fixed base at its rest position and a keycap on a prismatic joint along z."""
        c, kb = self.client, self.keyboard
        # Keycap footprint in its own frame: key x (along the row) is the base frame's -y at yaw 0.
        half = [max(key.size[1] / 2000 - KEY_GAP_M / 2, 0.003), max(key.size[0] / 2000 - KEY_GAP_M / 2, 0.003),
                self._cap_m / 2]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=KEY_COLOR, physicsClientId=c)
        yaw = self._truth.pose.yaw + math.radians(key.angle_deg)
        body = p.createMultiBody(
            baseMass=0, basePosition=[xy[0], xy[1], z], baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
            linkMasses=[KEY_MASS_KG], linkCollisionShapeIndices=[col], linkVisualShapeIndices=[vis],
            linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[p.JOINT_PRISMATIC], linkJointAxis=[[0, 0, 1]], physicsClientId=c)
        # createMultiBody takes no joint limits: the stop at full travel is set here (and enforced).
        p.changeDynamics(body, 0, jointLowerLimit=-kb.travel_mm / 1000, jointUpperLimit=0.0, jointDamping=0.02,
                         lateralFriction=0.8, contactStiffness=1000.0, contactDamping=20.0, physicsClientId=c)
        # The return spring: a force-limited servo to the rest position, about a switch's force.
        p.setJointMotorControl2(body, 0, p.POSITION_CONTROL, targetPosition=0.0, force=SPRING_FORCE_N,
                                positionGain=0.5, velocityGain=1.0, maxVelocity=KEY_RETURN_M_S, physicsClientId=c)
        return body

    def _keys_asleep(self) -> None:
        """Every key at rest goes to sleep in the physics, and may sleep again once back at rest: Bullet
        then skips it (a tick costs a third: 0.48 against 1.6 ms on keyboard D) until something awake
        touches it, the robot's finger, which wakes it (the robot itself never sleeps). Put to sleep
        here, where every key was just set at rest, so a scene's physics is the same however it came
        to be (built, or restored by set_pose)."""
        c, state = self.client, p.ACTIVATION_STATE_ENABLE_SLEEPING | p.ACTIVATION_STATE_SLEEP
        for body in self.key_bodies:        # (the state is the whole body's: its key link's with it)
            p.changeDynamics(body, -1, activationState=state, physicsClientId=c)

    def step(self) -> None:
        p.stepSimulation(physicsClientId=self.client)
        self.steps += 1
        self._scan_switches()
        if self.gui:        # a window is for watching: keep simulated time in step with the clock
            now = time.monotonic()
            self._wall0 = self._wall0 if self._wall0 is not None else now - self.time
            ahead = self.time - (now - self._wall0)
            if ahead > 0:
                time.sleep(ahead)

    @property
    def time(self) -> float:
        return self.steps * PHYSICS_DT

    def _scan_switches(self) -> None:
        """The keyboard's electronics: travel past actuation -> down, reported at once; back above the
        hysteresis -> up, reported once the switch has stayed open for the debounce time; each change
        then final for that long (QMK's eager-press, deferred-release debouncing). A deferred release
        matters where a stiff finger holds a key still near its actuation point (the real arm's, in
        the emulator): Bullet drops the finger's contact for a tick every 20 ms or so and the key's
        return servo springs it up by up to 0.42 mm, past a laptop key's 0.25 mm hysteresis, for one
        4 ms tick (reported at once, a held key typed itself again: the emulator's doubled keys).
        Only a key the robot touches in this tick, or one not back at rest since, can have travelled:
        the others are not read (reading all 100 cost 0.8 ms a tick)."""
        kb, c = self.keyboard, self.client
        act, rel = kb.actuation_mm / 1000, (kb.actuation_mm - kb.hysteresis_mm) / 1000
        stop = kb.travel_mm / 1000
        touched = {self._key_of_body.get(contact[2]) for contact in p.getContactPoints(bodyA=self.robot, physicsClientId=c)}
        touched.discard(None)
        for i in sorted(touched | self._keys_moving):
            body = self.key_bodies[i]
            position, speed = p.getJointState(body, 0, physicsClientId=c)[:2]
            travel = -position
            if travel > stop:
                # Bullet's joint limits are soft (a pushed key sinks ~1 mm past them and bounces);
                # a real switch's bottom is rigid and absorbs the impact.
                p.resetJointState(body, 0, -stop, 0.0, physicsClientId=c)
                travel = stop
            self._keys_moving.add(i)
            if self.time - self.key_changed[i] < DEBOUNCE_S:
                continue
            if not self.key_down[i] and travel >= act:
                self._switch(i, True)
            elif self.key_down[i] and travel < rel and i not in self.sticky_keys:
                opened = self._open_since.setdefault(i, self.time)
                if self.time - opened >= DEBOUNCE_S - 1e-9:
                    self._switch(i, False)
            else:
                self._open_since.pop(i, None)
            if i not in touched and not self.key_down[i] and travel < KEY_AT_REST_M and abs(speed) < 1e-3:
                self._keys_moving.discard(i)

    def _switch(self, i: int, down: bool) -> None:
        self.key_down[i] = down
        self.key_changed[i] = self.time
        self._open_since.pop(i, None)
        if down and i in self.sticky_keys:      # its stem jams at the bottom of its travel
            p.setJointMotorControl2(self.key_bodies[i], 0, p.POSITION_CONTROL, targetPosition=-self.keyboard.travel_mm / 1000,
                                    force=5.0, physicsClientId=self.client)
        if i in self.dead_keys:
            return
        key = self.keyboard.keys[i]
        event = KeyEvent(key.index, key.name, down, self.time)
        self.events.append(event)
        if down:        # where the fingertips truly were, for scoring the press
            self._event_tips[event] = self.true_tips()
            while len(self._event_tips) > EVENT_TIPS_KEPT:     # a long text must not grow memory
                del self._event_tips[next(iter(self._event_tips))]
        p.changeVisualShape(self.key_bodies[i], 0, rgbaColor=PRESSED_COLOR if down else self._key_rgba[i],
                            physicsClientId=self.client)

    def key_travel(self, i: int) -> float:
        return -p.getJointState(self.key_bodies[i], 0, physicsClientId=self.client)[0]

    # The robot's true state, from the physics (not from its encoders) ---------------------------
    def link_pose(self, link: str) -> np.ndarray:
        """4x4 pose of a robot link's frame in the base frame, as the physics has it."""
        state = p.getLinkState(self.robot, self.link_index[link], computeForwardKinematics=True,
                               physicsClientId=self.client)
        out = np.eye(4)
        out[:3, :3] = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        out[:3, 3] = np.array(state[4]) - [0.0, 0.0, self.base_z]
        return out

    def true_tips(self) -> dict[str, np.ndarray]:
        """Both pressing points (the tips of the press actuators), base frame."""
        return {arm: self.link_pose(self.model.arms[arm].press_tip_frame)[:3, 3] for arm in ARMS}

    def true_camera_pose(self) -> np.ndarray:
        """The camera's true optical frame: the head's true pose and the camera's true mounting."""
        return self.link_pose(self.model.camera.frame) @ self.appearance.camera_error

    # Rendering ----------------------------------------------------------------------------------
    def render(self, eye, target, up, width, height, vfov_deg, near=0.05, far=3.0, segmentation=False,
               frustum=None):
        """An RGB image (HxWx3 uint8) in the scene's light; with `segmentation`, also the per-pixel
        body/link mask (pybullet's objectUniqueId + ((linkIndex + 1) << 24)). `frustum` (left, right,
        bottom, top at the near plane) replaces the symmetric field of view: an off-axis view, i.e. a
        crop of the full image rendered at its own resolution."""
        c, a = self.client, self.appearance
        view = p.computeViewMatrix(eye, target, up, physicsClientId=c)
        proj = (p.computeProjectionMatrix(*frustum, near, far, physicsClientId=c) if frustum is not None else
                p.computeProjectionMatrixFOV(vfov_deg, width / height, near, far, physicsClientId=c))
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation else p.ER_NO_SEGMENTATION_MASK
        out = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
                               lightDirection=list(a.light_direction), lightColor=list(a.light_color),
                               lightAmbientCoeff=a.ambient, lightDiffuseCoeff=a.diffuse,
                               lightSpecularCoeff=a.specular, flags=flags, physicsClientId=c)
        rgb = np.asarray(out[2], np.uint8).reshape(height, width, 4)[:, :, :3].copy()
        if segmentation:
            return rgb, np.asarray(out[4], np.int64).reshape(height, width)
        return rgb

    def render_camera(self, size: tuple[int, int], hfov_deg: float, near: float, far: float,
                      segmentation: bool = False, region=None):
        """What the head camera sees from where it truly is (the head's physical pose, the camera's true
        mounting): the full horizontal field of view at `size` (W, H), blur and noise added to the RGB
        image. `region` ((u0, v0, u1, v1) in pixels of a full frame of `size`) renders only that part of
        the view, at its own pixel size."""
        pose = self.true_camera_pose()
        eye = pose[:3, 3] + [0, 0, self.base_z]
        forward, down = pose[:3, 2], pose[:3, 1]
        width, height = size
        vfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov_deg) / 2) * height / width))
        frustum = None
        if region is not None:
            u0, v0, u1, v1 = map(float, region)
            f = (width / 2) / math.tan(math.radians(hfov_deg) / 2)          # px; square pixels
            frustum = ((u0 - width / 2) / f * near, (u1 - width / 2) / f * near,
                       (height / 2 - v1) / f * near, (height / 2 - v0) / f * near)
            width, height = int(round(u1 - u0)), int(round(v1 - v0))
        out = self.render(eye.tolist(), (eye + forward).tolist(), (-down).tolist(), width, height, vfov, near, far,
                          segmentation, frustum)
        if segmentation:
            return degrade(out[0], self.appearance, self._noise), out[1]
        return degrade(out, self.appearance, self._noise)

    def render_overview(self, width=480, height=360) -> np.ndarray:
        """A third-person view facing the robot across the table (videos, not the robot)."""
        z = self.base_z + self.config.table_z
        return self.render([0.9, 0.0, z + 0.62], [0.2, 0.0, z + 0.1], [0, 0, 1], width, height, 52.0)

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None


MIN_CASE_M = 0.002      # the thinnest case the simulator builds under a keyboard's keys
MIN_CAP_M = 0.0015      # the thinnest keycaps it builds


def key_rise(keyboard: Keyboard, tilt_deg: float) -> np.ndarray:
    """Each key's top above (or below) the home row's on a keyboard up on its feet at `tilt_deg`, its
    rows rising towards the back (m)."""
    if not tilt_deg:
        return np.zeros(len(keyboard.keys))
    home = reference_keys(keyboard)[0].center[1]
    return math.tan(math.radians(tilt_deg)) * (np.array([k.center[1] for k in keyboard.keys]) - home) / 1000


def _room(keyboard: Keyboard, rise: np.ndarray) -> float:
    """Height for the keycaps and the case under the lowest key: its top less a key's travel and 1 mm,
    so that the case top stays below the keycaps even at full travel and only the stop limits a key."""
    return keyboard.height_mm / 1000 + min(0.0, float(rise.min())) - keyboard.travel_mm / 1000 - 0.001


def _cap_thickness(keyboard: Keyboard, rise: np.ndarray) -> float:
    """The keycaps' thickness: CAP_THICKNESS_M, or what a low keyboard leaves over the thinnest case (one
    8 mm high, 1.5 mm travel: 3.5 mm caps; with 6 mm caps they sat on the case and no key could move)."""
    return min(CAP_THICKNESS_M, _room(keyboard, rise) - MIN_CASE_M)


def check_buildable(keyboard: Keyboard, tilt_deg: float = 0.0) -> None:
    """Raises ValueError where the simulator cannot build `keyboard` (tilted `tilt_deg`): too thin for its
    keys' travel."""
    if _cap_thickness(keyboard, key_rise(keyboard, tilt_deg)) >= MIN_CAP_M:
        return
    if tilt_deg and _cap_thickness(keyboard, key_rise(keyboard, 0.0)) >= MIN_CAP_M:
        raise ValueError(f"keyboard '{keyboard.name}' is too thin for the simulator to tilt it {tilt_deg:g} deg "
                         "(its front keys would sink into the case)")
    raise ValueError(f"keyboard '{keyboard.name}' is too thin for its keys: key tops {keyboard.height_mm:g} mm over "
                     f"the table leave no room for {keyboard.travel_mm:g} mm of travel (height_mm must be at least "
                     f"{keyboard.travel_mm + (0.001 + MIN_CASE_M + MIN_CAP_M) * 1000:g})")


class _Truth:
    """The scene's ground truth, kept apart so that only SimGroundTruth hands it out."""

    def __init__(self, pose: ScenePose, keyboard: Keyboard, table_z: float, rise: np.ndarray):
        self.pose = pose
        self.table_z = table_z
        self.key_centres = keyboard_to_base(pose, np.array([k.center for k in keyboard.keys]))
        self.key_top_z = keyboard.key_tops_z(table_z)      # the home row's
        self.key_tops = self.key_top_z + rise                     # each key's


class SimGroundTruth:
    """The simulator's answer key, for rewards, labels and scoring only. The typing path never
    receives this object (tests/test_ground_truth.py proves it)."""

    def __init__(self, world: SimWorld):
        self._world = world

    @property
    def pose(self) -> ScenePose:
        return self._world._truth.pose

    def key_centre(self, key_index: int) -> np.ndarray:
        """Base-frame xyz (m) of the top centre of a key at rest."""
        t = self._world._truth
        return np.array([*t.key_centres[key_index], t.key_tops[key_index]])

    def press_error_mm(self, key_index: int, tip: np.ndarray) -> float:
        """Distance in the keyboard plane from a fingertip to the key's true centre."""
        return float(np.linalg.norm(np.asarray(tip)[:2] - self.key_centre(key_index)[:2]) * 1000)

    def tips(self) -> dict[str, np.ndarray]:
        """Where both pressing points truly are now (base frame)."""
        return self._world.true_tips()

    def tip_at(self, event: KeyEvent, arm: str) -> np.ndarray:
        """Where `arm`'s pressing point truly was when the key-down `event` happened (base frame)."""
        return self._world._event_tips[event][arm]

    @property
    def table_z(self) -> float:
        return self._world._truth.table_z

    @property
    def faults(self):
        """The run's injected faults (sim_faults.SimFaults), or None: the harness tells them how far the
        run has got and reports them; the robot's side never sees them."""
        return self._world.faults

    @property
    def unknowns(self) -> Unknowns:
        return self._world.unknowns

    # Labels for learning (perception.dataset) --------------------------------------------------
    def camera_pose(self) -> np.ndarray:
        """The camera's true optical frame (base frame, 4x4)."""
        return self._world.true_camera_pose()

    def case_corners(self) -> np.ndarray:
        """8x3 base-frame corners of the keyboard's outer box: the case on the table up to the key tops."""
        w = self._world
        t, kb = w._truth, w.keyboard
        half = np.array(kb.case_size) / 2
        xy = keyboard_to_base(t.pose, np.array([[-half[0], -half[1]], [half[0], -half[1]],
                                                [half[0], half[1]], [-half[0], half[1]]]))
        bottom = np.column_stack([xy, np.full(4, t.table_z)])
        top = np.column_stack([xy, np.full(4, t.key_top_z)])
        return np.vstack([bottom, top])

    def segmentation(self, driver: "SimDriver", size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """The head camera's frame and its per-pixel (body, link) mask, both at `size`."""
        cam = driver.model.camera
        return self._world.render_camera(size, cam.hfov_deg, cam.near, cam.far, segmentation=True)

    @property
    def robot_body(self) -> int:
        return self._world.robot

    def link_index(self, name: str) -> int:
        return self._world.joint_index[name]


class SimDriver(Driver):
    """The driver interface over a SimWorld: only what a real robot could sense."""

    control_dt = PHYSICS_DT
    senses_contact = True
    senses_finger_force = True      # the press actuator's applied force, as its motor reports it

    def __init__(self, world: SimWorld):
        super().__init__(world.model)
        self._world = world
        w, c = world, world.client
        self._arm_idx = {n: w.joint_index[n] for n in self.model.arm_joints}
        # The head's servos hold their pose too (they were left free, and the head swung with the torso
        # whenever the arms moved: the camera moved under a policy that looks while it moves).
        self._head_idx = {n: w.joint_index[n] for n in self.model.head_joints}
        self._held_idx = [*self._arm_idx.values(), *self._head_idx.values()]
        self._press_idx = {arm: w.joint_index[self.model.arms[arm].press_joint] for arm in ARMS}
        self._all_idx = {n: i for n, i in w.joint_index.items()
                         if p.getJointInfo(w.robot, i, physicsClientId=c)[2] != p.JOINT_FIXED}
        home = self.ik.home().q
        self.head_q = dict(self.model.head_pose)    # where the head's servos hold it (typist never moves it)
        for name, value in {**home, **self.head_q}.items():
            p.resetJointState(w.robot, w.joint_index[name], value + self._offset(name), physicsClientId=c)
        self.release("left")
        self.release("right")
        self._q_cmd = {n: home[n] for n in self.model.arm_joints}
        self._qd_cmd = {n: 0.0 for n in self.model.arm_joints}
        self._q_arm = dict(self._q_cmd)     # where the arm joints physically are (encoder units): where
        # commanded, unless an injected fault blocks or slows an arm
        world.mark_rest_state()

    def render_overview(self) -> np.ndarray:
        """A third-person view of the scene, for videos (not something the robot sees)."""
        return self._world.render_overview()

    def close(self) -> None:
        self._world.close()

    def time(self) -> float:
        return self._world.time

    def _offset(self, joint: str) -> float:
        """The joint's true zero offset: the physical angle is the encoder's reading plus this."""
        return self._world.unknowns.offset(joint)

    def joint_positions(self) -> dict[str, float]:
        w = self._world
        states = p.getJointStates(w.robot, list(self._all_idx.values()), physicsClientId=w.client)
        offsets = w.unknowns.offsets
        return {n: s[0] - offsets.get(n, 0.0) for n, s in zip(self._all_idx, states)}

    def press_extension(self, arm: str) -> float:
        w = self._world
        return p.getJointState(w.robot, self._press_idx[arm], physicsClientId=w.client)[0]

    def _hw_keystrokes(self) -> list[KeyEvent]:
        events, self._world.events = self._world.events, []
        faults = self._world.faults
        return faults.deliver(events, self.time()) if faults is not None else events

    def _camera(self, grab):
        faults = self._world.faults
        return faults.camera(grab) if faults is not None else grab()

    def _hw_camera_frame(self, size: tuple[int, int] | None = None):
        cam = self.model.camera
        size = size or (cam.width, cam.height)
        return self._camera(lambda: (self._world.render_camera(size, cam.hfov_deg, cam.near, cam.far), self.time()))

    def _hw_camera_region(self, region: tuple[int, int, int, int], size: tuple[int, int]):
        # Only the region is rendered (an off-axis view): the same pixels as cropping a full frame.
        cam = self.model.camera

        def grab():
            crop = self._world.render_camera((cam.width, cam.height), cam.hfov_deg, cam.near, cam.far, region=region)
            u0, v0, u1, v1 = map(int, region)       # what lies outside the camera's frame it cannot see
            crop[:max(0, -v0)] = 0
            crop[max(0, cam.height - v0):] = 0
            crop[:, :max(0, -u0)] = 0
            crop[:, max(0, cam.width - u0):] = 0
            return cv2.resize(crop, tuple(size), interpolation=cv2.INTER_AREA), self.time()
        return self._camera(grab)

    def jump_to(self, q: dict[str, float]) -> None:
        """Simulator only: put arm joints at `q` at once (still inside the safety limits). Datasets and
        RL training use it to skip the time of slow, uneventful arm motions; presses stay physical."""
        self.check_joint_target(q)
        self._stop_motion()             # (a teleport is no motion: the next one starts from rest)
        for name, value in q.items():
            self._q_cmd[name], self._qd_cmd[name] = value, 0.0
            self._q_arm[name] = self._commanded[name] = value
        self._hold_arms()       # every servoed joint where it is commanded, the head included

    def _hw_set_joints(self, q: dict[str, float]) -> None:
        for name, value in q.items():
            self._qd_cmd[name] = (value - self._q_cmd[name]) / self.control_dt
            self._q_cmd[name] = value

    def _hold_arms(self) -> None:
        """Stiff position servos, kinematically: every physics step the arm joints are where they
        were commanded (with the commanded velocity, so contacts see a moving arm), the head joints
        at the head pose."""
        w = self._world
        offsets = w.unknowns.offsets
        # One call for all the joints (one resetJointState each cost as much as a physics step).
        values = [[self._q_arm[n] + offsets.get(n, 0.0)] for n in self._arm_idx] + \
                 [[self.head_q[n] + offsets.get(n, 0.0)] for n in self._head_idx]
        speeds = [[self._qd_cmd[n]] for n in self._arm_idx] + [[0.0]] * len(self._head_idx)
        p.resetJointStatesMultiDof(w.robot, self._held_idx, values, speeds, physicsClientId=w.client)
        for name in self._arm_idx:
            self._qd_cmd[name] = 0.0

    def _hw_press(self, arm: str, extension: float, force: float) -> None:
        w = self._world
        p.setJointMotorControl2(w.robot, self._press_idx[arm], p.POSITION_CONTROL, targetPosition=extension,
                                force=force, maxVelocity=self.model.press_speed, positionGain=0.2,
                                physicsClientId=w.client)

    def _hw_lower(self, arm: str, extension: float) -> None:
        # A stiff position servo (at the press speed, then still): the soft gain of a press would creep
        # up on the extension for 100 ms.
        w = self._world
        p.setJointMotorControl2(w.robot, self._press_idx[arm], p.POSITION_CONTROL, targetPosition=extension,
                                force=self.model.press_force, maxVelocity=self.model.press_speed, positionGain=1.0,
                                physicsClientId=w.client)

    def _hw_finger_forces(self) -> dict[str, float]:
        w = self._world
        return {arm: float(p.getJointState(w.robot, idx, physicsClientId=w.client)[3])
                for arm, idx in self._press_idx.items()}

    def _follow(self) -> None:
        """One physics step of the arm servos: at the command (stiff servos), unless a fault blocks an arm
        (its joints stay put) or slows it (a first-order lag)."""
        faults = self._world.faults
        if faults is None:
            self._q_arm.update(self._q_cmd)
            return
        from .sim_faults import LAG_TAU_S
        for arm in ARMS:
            joints = self.model.arms[arm].joints
            if arm in faults.stalled:
                for n in joints:
                    self._qd_cmd[n] = 0.0
            elif arm in faults.lagging:
                k = min(1.0, PHYSICS_DT / LAG_TAU_S)
                for n in joints:
                    step = k * (self._q_cmd[n] - self._q_arm[n])
                    self._q_arm[n] += step
                    self._qd_cmd[n] = step / PHYSICS_DT
            else:
                for n in joints:
                    self._q_arm[n] = self._q_cmd[n]
        torso = self.model.torso_joint
        if not faults.stalled and not faults.lagging:
            self._q_arm[torso] = self._q_cmd[torso]
        elif not faults.stalled:
            self._q_arm[torso] += min(1.0, PHYSICS_DT / LAG_TAU_S) * (self._q_cmd[torso] - self._q_arm[torso])

    def wait_motion(self, joints: set[str] | None = None, timeout: float = 10.0) -> None:
        """The trajectory's end, and then the arm's arrival: every joint within SETTLE_TOL_RAD of its
        goal, as the encoders show it (a slow arm arrives late), or the motion is stopped."""
        super().wait_motion(joints, timeout)
        start = self.time()
        while True:
            q = self.joint_positions()
            errors = {n: abs(q[n] - v) for n, v in self._q_cmd.items() if joints is None or n in joints}
            name = max(errors, key=errors.get)
            if errors[name] <= SETTLE_TOL_RAD:
                if self.time() - start > 0.05:
                    self.note("waited for the arms to arrive after their motions (they lag their commands)",
                              self.time() - start)
                return
            if self.time() - start > SETTLE_TIME_S:
                self._halt(f"joint {name} did not reach its goal ({errors[name]:.3f} rad off {SETTLE_TIME_S:g} s "
                           "after its motion: blocked?); motion stopped, fingers lifted")
            self.advance(self.control_dt)

    def _halt(self, why: str) -> None:
        """Stop where the arms are, lift both fingers, then raise."""
        self._stop_motion()
        q = self.joint_positions()
        for n in self._q_cmd:
            self._q_cmd[n] = self._commanded[n] = q[n]
        for arm in ARMS:
            self.release(arm)
        end = self.time() + 0.3
        while self.time() < end:
            self._hw_advance(self.control_dt)
        raise DriverError(why)

    def _hw_advance(self, dt: float) -> None:
        for _ in range(max(1, round(dt / PHYSICS_DT))):
            self._follow()
            self._hold_arms()
            self._world.step()
            self._hold_arms()     # no sag: the servos hold the commanded pose between ticks


def driver_joints(model: RobotModel) -> list[str]:
    """The servoed revolute joints, whose zero offsets a randomised scene draws: torso, arms, head."""
    return list(model.arm_joints) + list(model.head_joints)


def scene_unknowns(seed: int, model: RobotModel) -> Unknowns:
    """The randomised scene's unknowns for `seed`: the table height and every servoed joint's offset."""
    return sample_unknowns(np.random.default_rng([seed, 2]), driver_joints(model))


def open_sim(keyboard: Keyboard, seed: int, yaw_range_deg: float = 5.0, gui: bool = False,
             randomize: bool = False, faults=(), count: str = "characters",
             tilt_deg: float = 0.0) -> tuple[SimDriver, SimGroundTruth]:
    """A fresh simulated scene for one run: the driver (for the robot's side) and the ground truth
    (for scoring only; never hand it to calibration or typing). `randomize` draws the scene's look
    (light, colours, camera mounting, noise) and its unknowns (table height, joint zero offsets) from
    the seed as well (sim_appearance). `faults` (sim_faults.Fault) are injected as the run reaches them
    (`count`: characters of a text, or keystrokes); the ground truth's `faults` drives and reports them.
    `tilt_deg`: the keyboard up on its feet, its rows rising towards the back (Unknowns.keyboard_tilt_deg)."""
    config = SceneConfig(yaw_range_deg=yaw_range_deg)
    model = load_robot()
    appearance = sample_appearance(np.random.default_rng([seed, 1])) if randomize else PLAIN
    unknowns = scene_unknowns(seed, model) if randomize else KNOWN
    if tilt_deg:
        unknowns = replace(unknowns, keyboard_tilt_deg=float(tilt_deg))
    world = SimWorld(keyboard, sample_pose(keyboard, seed, config), model=model, config=config, gui=gui,
                     appearance=appearance, unknowns=unknowns)
    driver = SimDriver(world)
    if faults:
        from .sim_faults import SimFaults
        world.faults = SimFaults(world, list(faults), seed, count)
    # A scene's camera and joints are its seed's (the keyboard and its pose do not change them).
    driver.setup_id = f"sim-seed{seed}" + ("-randomized" if randomize else "")
    return driver, SimGroundTruth(world)
