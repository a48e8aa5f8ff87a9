"""The robot as robot-facing code holds it: the Driver interface and nothing else.

Calibration, typing and the policies receive `robot_view(driver)`, never the driver object itself. The
view forwards exactly the names of the Driver interface (sensing, safe commands, the robot's beliefs
about its setup); any other attribute, such as the simulated driver's world (key bodies, the camera's
true mounting), is an AttributeError. So the isolation of the simulator's ground truth is structural:
there is no attribute path from what the typing path holds to the truth. (tests/test_ground_truth.py
runs calibration, typing, every policy and the fault handling through it.)
"""
from __future__ import annotations

# What robot-facing code may use: drivers/base.py's public interface.
READABLE = frozenset({
    "model", "ik", "control_dt", "keystroke_overrun_m", "senses_contact", "time", "joint_positions", "camera_frame", "camera_region",
    "keystrokes", "final_keystrokes", "caps_lock_on", "press_extension", "tip_positions", "camera_pose", "nominal_camera_pose",
    "marker_positions", "check_tip", "check_joint_target", "move_joints", "move_path", "moving", "motion_left", "press",
    "lower", "hold_press", "release", "advance", "wait_motion", "note", "add_tick_hook", "remove_tick_hook",
    "camera_correction", "table_z", "setup_id", "speed_scale", "floor_z", "key_log", "incidents", "safety",
})
# The robot's beliefs about its own setup, which calibration measures and sets.
WRITABLE = frozenset({"camera_correction", "table_z", "setup_id", "speed_scale", "floor_z"})


def robot_view(driver):
    """`driver` seen through the Driver interface only (see the module's doc)."""

    class RobotView:
        __slots__ = ()

        def __getattr__(self, name):
            if name in READABLE:
                return getattr(driver, name)
            raise AttributeError(f"the robot has no '{name}' that robot-facing code may use "
                                 "(only the Driver interface: drivers/robot_view.py)")

        def __setattr__(self, name, value):
            if name not in WRITABLE:
                raise AttributeError(f"robot-facing code cannot set '{name}' on the robot")
            setattr(driver, name, value)

        def __repr__(self):
            return f"<robot view of a {type(driver).__name__}>"

    return RobotView()
