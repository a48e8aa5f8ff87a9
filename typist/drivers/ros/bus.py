"""The real robot's ROS 1 graph through rospy, as plain dicts.

The driver speaks to a small bus (publish, subscribe, call a service, close) with messages as dicts,
so its own logic runs the same over real ROS and over a test double. `RospyBus` is the real one: a
node on the robot's ROS network (ROS_MASTER_URI, or `--ros-master`), Debian's rospy underneath.
rospy allows one node per process: every bus of a process shares it, and a closed bus unregisters its
own publishers and subscribers, so a new one can connect again. Failures are DriverErrors, one line.

Time is ROS time (`now`, `sleep`): the wall clock on the robot (read monotonic), and a simulator's
`/clock` where the graph sets `/use_sim_time` (typist's framework emulator does, as Gazebo does). A simulated clock that
stops (its simulator died or hangs) is an error after CLOCK_TIMEOUT_S of wall time, never a sleep
without end.
"""
from __future__ import annotations

import importlib
import json
import os
import threading
import time
from typing import Callable

from ..base import DriverError
from .messages import PACKAGE, require_rospy, robotis_msgs

CONNECT_TIMEOUT_S = 5.0
CLOCK_TIMEOUT_S = 1.0       # wall seconds a simulated clock may stand still while the driver waits on it
_node_lock = threading.Lock()
_node_master: str | None = None


def _message_class(type_name: str, service: bool = False):
    package, name = type_name.split("/")
    if package == PACKAGE:
        msg, srv = robotis_msgs()
        return getattr(srv if service else msg, name)
    return getattr(importlib.import_module(f"{package}.{'srv' if service else 'msg'}"), name)


def to_dict(msg) -> dict:
    """A ROS message's fields, one level deep (nested messages stay objects)."""
    return {slot: getattr(msg, slot) for slot in msg.__slots__}


def _start_node(master: str) -> None:
    """rospy's one node for this process, on `master` (checked to be up first)."""
    global _node_master
    rospy = require_rospy()
    import rosgraph
    with _node_lock:
        if _node_master is not None:
            if _node_master != master:
                raise DriverError(f"this process is already on the ROS master {_node_master}, not {master}")
            return
        if not rosgraph.is_master_online(master):
            raise DriverError(f"no ROS master at {master} (is the robot's roscore running? set --ros-master)")
        os.environ["ROS_MASTER_URI"] = master
        rospy.init_node("typist", anonymous=True, disable_signals=True)
        _node_master = master


class RospyBus:
    """The bus over rospy. `master`: the ROS master's URI (default $ROS_MASTER_URI)."""

    def __init__(self, master: str | None = None, timeout: float = CONNECT_TIMEOUT_S):
        self.master = master or os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
        self.timeout = timeout
        _start_node(self.master)
        self._rospy = require_rospy()
        self._pubs: dict[str, object] = {}
        self._subs: list = []
        self.simulated_time = not self._rospy.rostime.is_wallclock()
        if self.simulated_time:
            # A live clock: not none yet (0), nor the last tick of a simulator this process outlived (a new
            # one's clock jumps ahead of it once it connects, which would cut every wait short).
            stale, deadline = self._rospy.get_time(), time.monotonic() + timeout
            while self._rospy.get_time() == stale:
                if time.monotonic() > deadline:
                    raise DriverError(f"the ROS graph keeps simulated time (/use_sim_time) but its /clock did "
                                      f"not move in {timeout:g} s")
                time.sleep(0.01)

    def now(self) -> float:
        """The robot's clock (s): a simulator's /clock, or else the wall clock's monotonic reading (ROS
        time is wall time there, and an NTP step must not stretch a control tick or cut a wait short)."""
        return self._rospy.get_time() if self.simulated_time else time.monotonic()

    def sleep(self, seconds: float) -> None:
        """Sleep `seconds` of ROS time; on a simulated clock, a DriverError if it stands still for
        CLOCK_TIMEOUT_S of wall time or goes back (a new simulator)."""
        if seconds <= 0:
            return
        if not self.simulated_time:
            time.sleep(seconds)
            return
        tick = self._rospy.rostime.get_rostime_cond()      # notified at every /clock
        start = last = self.now()
        moved = time.monotonic()
        while (now := self.now()) < start + seconds:
            if now < start:
                raise DriverError("the robot's clock (/clock) went back: its simulator restarted")
            if now > last:
                last, moved = now, time.monotonic()
            elif time.monotonic() - moved > CLOCK_TIMEOUT_S:
                raise DriverError(f"the robot's clock (/clock) stood still for {CLOCK_TIMEOUT_S:g} s")
            with tick:
                tick.wait(0.05)

    def _publisher(self, topic: str, type_name: str):
        if topic not in self._pubs:
            self._pubs[topic] = self._rospy.Publisher(topic, _message_class(type_name), queue_size=10)
        return self._pubs[topic]

    def _subscriber_nodes(self, topic: str) -> int:
        """How many nodes the master lists as subscribed to `topic` (each is one connection)."""
        import rosgraph
        _, subscribers, _ = rosgraph.Master(self._rospy.get_name()).getSystemState()
        return next((len(nodes) for name, nodes in subscribers if name == topic), 0)

    def publish(self, topic: str, type_name: str, fields: dict, wait: bool = False) -> None:
        """Publish; with `wait`, first wait (up to the timeout) until every node the master lists as a
        subscriber is connected, for one-shot commands that a new publisher would otherwise send before
        they listen (one connection is not enough: it may be another listener's, not the robot's). A
        listed node that never connects (a dead one the master still lists) delays it by the timeout."""
        pub = self._publisher(topic, type_name)
        if wait:
            deadline = time.monotonic() + self.timeout
            while pub.get_num_connections() == 0 or pub.get_num_connections() < self._subscriber_nodes(topic):
                if time.monotonic() > deadline:
                    if pub.get_num_connections() == 0:
                        raise DriverError(f"nothing on the robot listens to {topic}")
                    break
                time.sleep(0.01)
        pub.publish(_message_class(type_name)(**fields))

    def subscribe(self, topic: str, type_name: str, callback: Callable[[dict], None]) -> None:
        self._subs.append(self._rospy.Subscriber(topic, _message_class(type_name), lambda m: callback(to_dict(m)),
                                                 queue_size=5))

    def call(self, service: str, type_name: str, fields: dict) -> dict:
        cls = _message_class(type_name, service=True)
        try:
            self._rospy.wait_for_service(service, timeout=self.timeout)
            return to_dict(self._rospy.ServiceProxy(service, cls)(**fields))
        except self._rospy.ROSException:
            raise DriverError(f"the robot's service {service} did not answer in {self.timeout:g} s") from None
        except self._rospy.ServiceException as e:
            raise DriverError(f"the robot's service {service} failed: {e}") from None

    def close(self) -> None:
        for sub in self._subs:
            sub.unregister()
        for pub in self._pubs.values():
            pub.unregister()
        self._subs, self._pubs = [], {}


class TopicKeyInput:
    """Key events from a topic (std_msgs/String, JSON {"name", "down"}, and "index", the key's index in
    the layout, where the sender knows it): the framework emulator's keyboard report (a real keyboard
    is read from its Linux input device: EvdevKeyInput)."""

    def __init__(self, bus, topic: str, clock: Callable[[], float]):
        self.clock = clock
        self._lock = threading.Lock()
        self._events: list[tuple[str, bool, float]] = []
        bus.subscribe(topic, "std_msgs/String", self._on_event)

    def _on_event(self, msg: dict) -> None:
        event = json.loads(msg["data"])
        with self._lock:
            ref = f"#{event['index']}" if isinstance(event.get("index"), int) else event["name"]
            self._events.append((ref, bool(event["down"]), self.clock()))

    def poll(self) -> list[tuple[str, bool, float]]:
        with self._lock:
            out, self._events = self._events, []
        return out
