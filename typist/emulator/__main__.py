"""python -m typist.emulator [--keyboard A] [--seed N] [--randomize] [--ros-master URI]

Starts a ROS 1 node that behaves as the THORMANG3's ROBOTIS framework, over a simulated robot at a
simulated keyboard; `typist ... --robot thormang3 --key-topic /typist/emulator/keyboard` then drives
it as it would drive the robot. Needs a running ROS master (roscore) and Debian's rospy."""
from __future__ import annotations

import argparse
import os
import sys


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m typist.emulator", description=__doc__.splitlines()[0])
    ap.add_argument("--keyboard", default="A", help="built-in keyboard on the simulated table")
    ap.add_argument("--keyboard-file", help="or any keyboard-layout-editor file")
    ap.add_argument("--seed", type=int, default=0, help="the scene's seed (keyboard pose; looks with --randomize)")
    ap.add_argument("--randomize", action="store_true", help="randomised looks and unknowns, as typist's --randomize")
    ap.add_argument("--yaw-range", type=float, default=5.0)
    ap.add_argument("--ros-master", help="ROS master URI (default $ROS_MASTER_URI)")
    args = ap.parse_args(argv)
    from ..keyboard import KeyboardError, builtin_keyboard, load_keyboard
    try:
        kb = load_keyboard(args.keyboard_file) if args.keyboard_file else builtin_keyboard(args.keyboard)
    except KeyboardError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.ros_master:
        os.environ["ROS_MASTER_URI"] = args.ros_master
    try:
        import rosgraph
        import rospy
    except ImportError:
        print("error: the emulator needs ROS 1's rospy (Debian: python3-rospy)", file=sys.stderr)
        return 2
    master = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    if not rosgraph.is_master_online(master):
        print(f"error: no ROS master at {master} (start roscore)", file=sys.stderr)
        return 2
    rospy.init_node("robotis_framework_emulator", disable_signals=True)
    from .framework import FrameworkEmulator
    emulator = FrameworkEmulator(kb, args.seed, args.randomize, args.yaw_range)
    print("emulator running", flush=True)
    try:
        emulator.spin()
    except KeyboardInterrupt:
        pass
    finally:
        rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
