"""ROS 1 message classes for the real robot's interface, without a catkin workspace.

std_msgs and sensor_msgs come from Debian's python3-std-msgs and python3-sensor-msgs. The ROBOTIS
framework's own robotis_controller_msgs are not packaged anywhere these machines reach, so their
definitions live beside this module (written from their field lists) and genpy, the generator catkin
itself runs, turns them into Python classes in a temporary folder at first use. The definitions'
text fixes each message's MD5 sum, so the classes talk to the real framework.
"""
from __future__ import annotations

import functools
import importlib
import shutil
import sys
import tempfile
from pathlib import Path

PACKAGE = "robotis_controller_msgs"
DEFINITIONS = Path(__file__).with_name(PACKAGE)
STD_MSGS = Path("/usr/share/std_msgs/msg")      # Debian's ros-std-msgs: Header, for StatusMsg


class RosUnavailable(ImportError):
    """ROS 1's Python client is not installed (Debian: python3-rospy, see docs/real-robot.md)."""


def require_rospy():
    """The rospy module, or a one-line reason why it cannot be had."""
    try:
        import rospy
    except ImportError:
        raise RosUnavailable("the real-robot driver needs ROS 1's rospy (Debian: apt install python3-rospy "
                             "python3-sensor-msgs python3-genpy ros-std-msgs; a venv made with "
                             "--system-site-packages sees them)") from None
    return rospy


@functools.lru_cache(maxsize=1)
def robotis_msgs():
    """(msg module, srv module) of robotis_controller_msgs, generated on first use."""
    require_rospy()
    try:
        from genpy.generator import MsgGenerator, SrvGenerator
    except ImportError:
        raise RosUnavailable("generating robotis_controller_msgs needs genpy (Debian: python3-genpy)") from None
    if not (STD_MSGS / "Header.msg").is_file():
        raise RosUnavailable(f"generating robotis_controller_msgs needs std_msgs' definitions in {STD_MSGS} "
                             "(Debian: ros-std-msgs)")
    root = Path(tempfile.mkdtemp(prefix="typist-ros-msgs-"))
    try:
        return _generate_and_import(root, MsgGenerator(), SrvGenerator())
    finally:
        # The classes are in memory once imported: the folder goes at once, not at exit (a process
        # killed before its exit left one behind in /tmp for every run).
        if str(root) in sys.path:
            sys.path.remove(str(root))
        shutil.rmtree(root, ignore_errors=True)


def _generate_and_import(root: Path, msg_generator, srv_generator):
    search = {PACKAGE: [str(DEFINITIONS / "msg")], "std_msgs": [str(STD_MSGS)]}
    for kind, generator in (("msg", msg_generator), ("srv", srv_generator)):
        out = root / PACKAGE / kind
        out.mkdir(parents=True)
        files = sorted(str(f) for f in (DEFINITIONS / kind).glob(f"*.{kind}"))
        if generator.generate_messages(PACKAGE, files, str(out), search) != 0:
            raise RosUnavailable(f"genpy could not generate robotis_controller_msgs/{kind}")
        names = [Path(f).stem for f in files]
        (out / "__init__.py").write_text("".join(f"from ._{n} import *\n" for n in names))
    (root / PACKAGE / "__init__.py").write_text("")
    sys.path.insert(0, str(root))
    return importlib.import_module(f"{PACKAGE}.msg"), importlib.import_module(f"{PACKAGE}.srv")
