"""A ROBOTIS framework emulator: robotis_controller's ROS 1 interface over the PyBullet THORMANG3.

A ROS node that behaves as the real robot's framework does, as read from its source
(ROBOTIS-Framework robotis_controller.cpp, ROBOTIS-THORMANG-MPC base and head-control modules;
shared/reference/thormang3/ROS_INTERFACE.md), so that typist's real-robot driver can be tested end to
end over real ROS without the robot:

- two control modes: in MotionModuleMode a joint whose module is "none" takes its goal from
  `/robotis/set_joint_states` and a joint that belongs to a module follows that module; in
  DirectControlMode the goals are stored and echoed on `/robotis/goal_joint_states`, but nothing is
  written to the motors: nothing moves (the real control loop's position write is commented out);
- per-joint module ownership: `/robotis/set_present_joint_ctrl_modules` and
  `/robotis/get_present_joint_ctrl_modules`, `/robotis/set_present_ctrl_modules`,
  `/robotis/enable_ctrl_module`, `/robotis/set_joint_ctrl_modules`, `/robotis/present_joint_ctrl_modules`;
- the base module's `/robotis/base/ini_pose` ("ini_pose": every joint to the standing pose along a
  minimum-jerk path in 4 s, then `/robotis/movement_done` "base_init");
- the head-control module's `/robotis/head_control/set_joint_states` (only while it owns the head;
  max(1, int(|d|/0.45)) s; "head_control", or "head_control_failed");
- `/robotis/present_joint_states` and `/robotis/goal_joint_states` every 8 ms, the head camera as
  sensor_msgs/Image, 640x480 rgb8, at 10 Hz on `/robotis/sensor/camera/image_raw`.

It keeps simulated time, as ROS simulators do (Gazebo): `/use_sim_time` is set and the simulated
clock goes out on `/clock`, paced to real time where the machine keeps up and slower where it does
not (a slow machine renders a camera frame in 140 ms and a physics step in 2 ms, and in wall time the
robot would fall ever further behind its commands, which no real robot does). Nodes on ROS time
(typist's driver takes its clock from ROS) see a robot that runs in step with its own clock; the real
robot's graph has no `/use_sim_time`, and ROS time is wall time there.

The real setup reads keystrokes from the keyboard's Linux input device; the emulator reports its
simulated keyboard's switches on a topic of its own (KEY_TOPIC, std_msgs/String, JSON {"name",
"down", "index"}: the key's index in the layout, since names repeat). For tests, FAULT_TOPIC injects
faults: "stall" (joint states stop), "stuck JOINT" (that joint ignores its goals), "clear". The robot
has no press actuator: the simulated finger stays retracted and a press is the arm's own motion, as on
the real robot. A streamed arm's fingertip stops on what is rigid (the table, the case, a key at the
bottom of its travel) as a real arm's does, its joints holding where they met it while the goals go
on down; the simulated arm is kinematic and would pass through (the base module's ini_pose still
does: typist runs it only with the arms hanging below the table).
"""
from __future__ import annotations

import json
import math
import threading
import time

import numpy as np

from ..drivers._pybullet import p
from ..drivers.sim import PHYSICS_DT, open_sim
from ..keyboard import Keyboard
from ..robot_model import ARMS

CONTROL_CYCLE_S = 0.008
CAMERA_PERIOD_S = 0.1
BEHIND_S = 0.05             # simulated time this far behind real time is given up, not caught up in a rush
KEY_TOPIC = "/typist/emulator/keyboard"
FAULT_TOPIC = "/typist/emulator/fault"
INI_POSE_S = 4.0
HEAD_SPEED_RAD_S = 0.45
# How far a streamed arm's fingertip may sink into something rigid before its joints stop there (the
# contact's own give; a key pressed by the finger yields, and sinks into it far less than this).
RIGID_SINK_M = 0.001
NEAR_KEY_M = 0.03           # keys whose centre is this close to a fingertip (across) are checked for it
# The base module's standing pose for the joints this robot has (thormang3_base_module/data/ini_pose.yaml, deg).
INI_POSE_DEG = {"r_arm_sh_p1": -25.0, "l_arm_sh_p1": 25.0, "r_arm_sh_r": -75.0, "l_arm_sh_r": 75.0,
                "r_arm_sh_p2": -5.0, "l_arm_sh_p2": 5.0, "r_arm_el_y": 30.0, "l_arm_el_y": -30.0,
                "r_arm_wr_r": 0.0, "l_arm_wr_r": 0.0, "r_arm_wr_y": 0.0, "l_arm_wr_y": 0.0,
                "r_arm_wr_p": 0.0, "l_arm_wr_p": 0.0, "torso_y": 0.0, "head_y": 0.0, "head_p": 0.0}


def minimum_jerk(start: dict[str, float], goal: dict[str, float], duration: float, t: float) -> dict[str, float]:
    s = min(max(t / duration, 0.0), 1.0) if duration > 0 else 1.0
    f = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    return {n: start[n] + f * (goal[n] - start[n]) for n in goal}


class FrameworkEmulator:
    def __init__(self, keyboard: Keyboard, seed: int = 0, randomize: bool = False, yaw_range_deg: float = 5.0):
        import rospy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Image, JointState
        from std_msgs.msg import String

        from ..drivers.ros.messages import robotis_msgs
        msg, srv = robotis_msgs()
        self.rospy, self.JointState, self.Image, self.String, self.msg = rospy, JointState, Image, String, msg
        self.sim, self.truth = open_sim(keyboard, seed, yaw_range_deg, randomize=randomize)
        model = self.sim.model
        self.joints = list(model.arm_joints) + list(model.head_joints)
        self.module_joints = {"base_module": list(self.joints), "head_control_module": list(model.head_joints),
                              "manipulation_module": list(model.arm_joints)}
        q = self.sim.joint_positions()
        self.goal = {n: q[n] for n in self.joints}          # what the framework holds as each joint's goal
        self.applied = dict(self.goal)                      # what the motors were last told
        self.owner = {n: "none" for n in self.joints}
        self.mode = "MotionModuleMode"
        self.motions: dict[str, tuple] = {}                 # module -> (start time, duration, start, goal, done msg)
        self.stalled, self.stuck = False, set()
        self._key_xy = None                                 # the keys' centres across (_held_by_surfaces)
        self.lock = threading.Lock()
        # Simulated time starts at the wall clock's now, so that a node that outlives one emulator never
        # sees the next one's clock go backwards (each runs at most as fast as real time).
        self.clock_start, self.steps = time.time(), 0     # simulated time: the start and physics steps since
        self.Clock = Clock
        rospy.set_param("/use_sim_time", True)      # read by the nodes that start from now on
        self.pub_clock = rospy.Publisher("/clock", Clock, queue_size=10)
        self.pub_present = rospy.Publisher("/robotis/present_joint_states", JointState, queue_size=10)
        self.pub_goal = rospy.Publisher("/robotis/goal_joint_states", JointState, queue_size=10)
        self.pub_modules = rospy.Publisher("/robotis/present_joint_ctrl_modules", msg.JointCtrlModule, queue_size=10,
                                           latch=True)
        self.pub_done = rospy.Publisher("/robotis/movement_done", String, queue_size=10)
        self.pub_status = rospy.Publisher("/robotis/status", msg.StatusMsg, queue_size=10)
        self.pub_image = rospy.Publisher("/robotis/sensor/camera/image_raw", Image, queue_size=2)
        self.pub_keys = rospy.Publisher(KEY_TOPIC, String, queue_size=100)
        rospy.Subscriber("/robotis/set_control_mode", String, self._on_mode)
        rospy.Subscriber("/robotis/set_joint_states", JointState, self._on_goals)
        rospy.Subscriber("/robotis/enable_ctrl_module", String, lambda m: self._enable(m.data))
        rospy.Subscriber("/robotis/set_joint_ctrl_modules", msg.JointCtrlModule,
                         lambda m: self._assign(list(m.joint_name), list(m.module_name)))
        rospy.Subscriber("/robotis/base/ini_pose", String, self._on_ini_pose)
        rospy.Subscriber("/robotis/head_control/set_joint_states", JointState, self._on_head)
        rospy.Subscriber(FAULT_TOPIC, String, self._on_fault)
        rospy.Service("/robotis/set_present_joint_ctrl_modules", srv.SetJointModule, self._srv_set_joint_modules)
        rospy.Service("/robotis/get_present_joint_ctrl_modules", srv.GetJointModule, self._srv_get_joint_modules)
        rospy.Service("/robotis/set_present_ctrl_modules", srv.SetModule, self._srv_set_module)
        self._publish_modules()

    # -- ownership ----------------------------------------------------------------------------------
    def _assign(self, joints: list[str], modules: list[str]) -> bool:
        if len(joints) != len(modules):
            return False
        with self.lock:
            for joint, module in zip(joints, modules):
                if joint not in self.owner:
                    continue
                if module in ("", "none"):
                    self.owner[joint] = "none"
                elif joint in self.module_joints.get(module, ()):
                    self.owner[joint] = module
            for module in list(self.motions):     # a module that lost its joints stops
                if not any(o == module for o in self.owner.values()):
                    del self.motions[module]
        self._publish_modules()
        return True

    def _enable(self, module: str) -> None:
        if module in ("", "none"):
            self._assign(list(self.joints), ["none"] * len(self.joints))
        elif module in self.module_joints:
            joints = self.module_joints[module]
            self._assign(joints, [module] * len(joints))

    def _publish_modules(self) -> None:
        with self.lock:
            names, owners = list(self.owner), list(self.owner.values())
        self.pub_modules.publish(self.msg.JointCtrlModule(joint_name=names, module_name=owners))

    def _srv_set_joint_modules(self, req):
        return {"result": self._assign(list(req.joint_name), list(req.module_name))}

    def _srv_get_joint_modules(self, req):
        with self.lock:
            names = [j for j in req.joint_name if j in self.owner]
            return {"joint_name": names, "module_name": [self.owner[j] for j in names]}

    def _srv_set_module(self, req):
        self._enable(req.module_name)
        return {"result": True}

    # -- commands -----------------------------------------------------------------------------------
    def _on_mode(self, m) -> None:
        if m.data in ("DirectControlMode", "MotionModuleMode"):
            with self.lock:
                self.mode = m.data

    def _on_goals(self, m) -> None:
        with self.lock:
            for name, value in zip(m.name, m.position):
                if name in self.goal and (self.mode == "DirectControlMode" or self.owner[name] == "none"):
                    self.goal[name] = float(value)

    def _status(self, module: str, text: str, level: int = 1) -> None:
        self.pub_status.publish(self.msg.StatusMsg(type=level, module_name=module, status_msg=text))

    def _on_ini_pose(self, m) -> None:
        if m.data != "ini_pose" or "base_module" in self.motions:
            return
        self._enable("base_module")
        with self.lock:
            target = {n: math.radians(INI_POSE_DEG[n]) for n in self.joints}
            self.motions["base_module"] = (self.sim_time, INI_POSE_S, dict(self.goal), target, "base_init")
        self._status("Base", "Start Init Pose")

    def _on_head(self, m) -> None:
        with self.lock:
            owned = all(self.owner[j] == "head_control_module" for j in self.module_joints["head_control_module"])
            busy = "head_control_module" in self.motions
        if not owned or busy:
            self._status("Head Control", "Not Enable" if not owned else "Head is busy.", 3)
            self.pub_done.publish(self.String(data="head_control_failed"))
            return
        with self.lock:
            start = {j: self.goal[j] for j in self.module_joints["head_control_module"]}
            target = dict(start)
            target.update({n: float(v) for n, v in zip(m.name, m.position) if n in target})
            duration = max(1.0, float(int(max(abs(target[j] - start[j]) for j in target) / HEAD_SPEED_RAD_S)))
            self.motions["head_control_module"] = (self.sim_time, duration, start, target, "head_control")

    def _on_fault(self, m) -> None:
        words = m.data.split()
        with self.lock:
            if words == ["stall"]:
                self.stalled = True
            elif len(words) == 2 and words[0] == "stuck":
                self.stuck.add(words[1])
            elif words == ["clear"]:
                self.stalled, self.stuck = False, set()

    # -- the control loop ---------------------------------------------------------------------------
    @property
    def sim_time(self) -> float:
        return self.clock_start + self.steps * PHYSICS_DT

    def _cycle(self) -> None:
        """One control cycle: the modules' motions, then the motors (MotionModuleMode only)."""
        now = self.sim_time
        finished = []
        with self.lock:
            for module, (t0, duration, start, target, done) in list(self.motions.items()):
                pose = minimum_jerk(start, target, duration, now - t0)
                for name, value in pose.items():
                    if self.owner[name] == module:
                        self.goal[name] = value
                if now - t0 >= duration:
                    del self.motions[module]
                    finished.append(done)
            if self.mode == "MotionModuleMode":
                held = self._held_by_surfaces()
                for name in self.joints:
                    if name not in self.stuck and name not in held:
                        self.applied[name] = self.goal[name]
            applied = dict(self.applied)
        for done in finished:
            self.pub_done.publish(self.String(data=done))
            self._status("Base" if done == "base_init" else "Head Control", "Finish")
        arms = {n: applied[n] for n in self.sim.model.arm_joints}
        self.sim._hw_set_joints(arms)
        self.sim.head_q = {n: applied[n] for n in self.sim.model.head_joints}

    def _held_by_surfaces(self) -> set[str]:
        """The joints of each streamed arm whose fingertip the last physics step found sunk into the
        table, the case or a key at its stop, where the goals would take that fingertip lower still:
        they stay as they are (a real arm stops there, its servos pushing; its encoders show it)."""
        sim, w = self.sim, self.sim._world
        if self._key_xy is None:        # (the keys move only up and down)
            self._key_xy = np.array([p.getBasePositionAndOrientation(b, physicsClientId=w.client)[0][:2]
                                     for b in w.key_bodies])
        held = set()
        for arm in ARMS:
            joints = sim.model.arms[arm].joints
            if any(self.owner[n] != "none" for n in joints):
                continue
            link = sim._press_idx[arm]
            tip = p.getLinkState(w.robot, link, physicsClientId=w.client)[0]
            near = np.flatnonzero(np.hypot(*(self._key_xy - tip[:2]).T) < NEAR_KEY_M)
            # (Closest points, not the step's contacts: the arm's kinematic reset after each step clears those.)
            sunk = any(c[8] < -RIGID_SINK_M for body in (w.table, w.case, *(w.key_bodies[i] for i in near))
                       for c in p.getClosestPoints(w.robot, body, 0.0, linkIndexA=link, physicsClientId=w.client))
            if not sunk:
                continue
            now = sim.ik.tip_positions({n: self.applied[n] for n in sim.model.arm_joints})[arm][2]
            then = sim.ik.tip_positions({n: self.goal[n] for n in sim.model.arm_joints})[arm][2]
            if then < now:
                held.update(joints)
        return held

    def _rigid_fingers(self) -> None:
        """The robot has no press actuator: the simulated finger's joint is put back in after every step,
        where a table it meets would push the force-limited one in and the arm would go on down."""
        w = self.sim._world
        for arm in ARMS:
            p.resetJointState(w.robot, self.sim._press_idx[arm], 0.0, 0.0, physicsClientId=w.client)

    def _publish_joint_states(self) -> None:
        """The encoders as the last physics step left them (none while stalled), and the goals."""
        header = _header(self._stamp())
        with self.lock:
            goal, stalled = [self.goal[n] for n in self.joints], self.stalled
        if not stalled:
            present = self.sim.joint_positions()
            self.pub_present.publish(self.JointState(header=header, name=self.joints,
                                                     position=[present[n] for n in self.joints]))
        self.pub_goal.publish(self.JointState(header=header, name=self.joints, position=goal))

    def _stamp(self):
        return self.rospy.Time.from_sec(self.sim_time)

    def _publish_image(self) -> None:
        frame = self.sim.camera_frame()
        h, w = frame.shape[:2]
        self.pub_image.publish(self.Image(header=_header(self._stamp(), "cam_link"), height=h, width=w,
                                          encoding="rgb8", is_bigendian=0, step=w * 3, data=frame.tobytes()))

    def _publish_keys(self) -> None:
        for ev in self.sim.keystrokes():
            self.pub_keys.publish(self.String(data=json.dumps({"name": ev.name, "down": ev.down,
                                                               "index": ev.key_index})))

    def spin(self, until=None) -> None:
        """Run in simulated time: physics every 1/240 s, a control cycle (and the joint states) every
        8 ms, the camera every 0.1 s, the clock on /clock after every physics step; at most as fast as
        real time, and where the machine is slower, slower (see the module's text)."""
        for arm in ARMS:
            self.sim.release(arm)
        next_cycle = next_image = self.sim_time
        paced_from = (time.monotonic(), self.sim_time)      # wall and simulated time, where pacing began
        self.pub_clock.publish(self.Clock(clock=self._stamp()))
        while not self.rospy.is_shutdown() and (until is None or not until()):
            if self.sim_time >= next_cycle:
                self._cycle()
                self._publish_joint_states()
                next_cycle += CONTROL_CYCLE_S
            if self.sim_time >= next_image:
                self._publish_image()
                next_image += CAMERA_PERIOD_S
            self.sim._hw_advance(PHYSICS_DT)
            self._rigid_fingers()
            self._publish_keys()
            self.steps += 1
            self.pub_clock.publish(self.Clock(clock=self._stamp()))
            ahead = (self.sim_time - paced_from[1]) - (time.monotonic() - paced_from[0])
            if ahead > 0:
                time.sleep(ahead)
            elif ahead < -BEHIND_S:
                paced_from = (time.monotonic(), self.sim_time)


def _header(stamp, frame: str = ""):
    from std_msgs.msg import Header
    return Header(stamp=stamp, frame_id=frame)
