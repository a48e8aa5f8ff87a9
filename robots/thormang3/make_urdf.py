"""Writes typist's THORMANG3 URDF (`thormang3.urdf`) from the kinematic facts of the real robot.

Run `python robots/thormang3/make_urdf.py` after changing a number here; the URDF is committed so that
nothing needs generating at run time. Link offsets, axes, joint limits and masses are the ones in
ROBOTIS's thormang3_description (summarised in shared/reference/thormang3/FACTS.md); the geometry is
typist's own: simple boxes and capsules that look like the robot to the head camera, collision shapes
for the forearms, hands and fingers, and a pointing finger on each hand.

The legs are left out: the pelvis is the fixed base, standing 0.723 m above the floor as in the
manipulation module's frame. The right arm mirrors the left: only y offsets and y-direction axes flip.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# Continuous speed of the Dynamixel-Pro motors (ROBOTIS e-manual): H54-100-S500-R 29.2 rev/min,
# H42-20-S300-R 29.2 rev/min -> 3.06 rad/s. Efforts are the continuous torques (25.3 and 5.1 N m).
H54 = {"velocity": 29.2 * 2 * math.pi / 60, "effort": 25.3}
H42 = {"velocity": 29.2 * 2 * math.pi / 60, "effort": 5.1}

# Left arm chain: (joint, origin xyz in parent, axis, lower, upper, motor, child mass kg)
LEFT_ARM = [
    ("sh_p1", (0.0, 0.152, 0.16), (0, 1, 0), -1.5708, 1.5708, H54, 0.194),
    ("sh_r", (0.057, 0.06, -0.039), (-1, 0, 0), -1.5708, 1.5708, H54, 0.875),
    ("sh_p2", (-0.057, 0.033, 0.0), (0, 1, 0), -1.5708, 1.5708, H54, 1.122),
    ("el_y", (0.03, 0.187, 0.057), (0, 0, -1), -1.2566, 1.2566, H54, 1.357),
    ("wr_r", (0.171, 0.03, -0.057), (1, 0, 0), -2.8274, 2.8274, H42, 0.087),
    ("wr_y", (0.039, 0.0, 0.045), (0, 0, -1), -1.4137, 1.4137, H42, 0.768),
    ("wr_p", (0.045, -0.045, -0.045), (0, -1, 0), -1.4137, 1.4137, H42, 0.565),
]
END_OFFSET = (0.145, 0.045, 0.0)      # *_arm_end_link in *_arm_wr_p_link (between the gripper fingers)

# The pointing finger: a stylus along the end frame's x axis (out of the hand). Its last part is a
# force-limited linear press actuator: the arm hovers, the tip extends until the key registers.
FINGER_LENGTH = 0.060                 # end frame -> tip at rest (m)
FINGER_RADIUS = 0.006
TIP_RADIUS = 0.004
PRESS_STROKE = 0.025                  # how far the press actuator can extend the tip (m)
PRESS_SPEED = 0.25                    # m/s, a small linear actuator's no-load speed
PRESS_FORCE = 2.0                     # N, the finger force cap (keys never pass their stop)

# Calibration markers: a bright ball on the back of each hand, where the head camera sees it whenever
# the finger points down. The robot shows them to its camera at known poses (forward kinematics) to
# measure how the camera is really mounted (typist.camera_calibration); on the real robot they are
# two painted balls of this size and colour (a colour unlike the table, the keys and the orange tip).
MARKER_RADIUS = 0.010
MARKER_CENTRE = (0.010 - MARKER_RADIUS, 0.045, 0.0)   # in *_arm_wr_p_link: resting on the hand's top face
MARKER_COLOUR = {"l": (0.95, 0.1, 0.8, 1), "r": (0.1, 0.6, 1.0, 1)}    # magenta left, sky blue right

WHITE = (0.85, 0.85, 0.82, 1)
GREY = (0.35, 0.35, 0.38, 1)
ORANGE = (0.95, 0.45, 0.1, 1)


def mirror(v):
    return (v[0], -v[1], v[2])


def fmt(v):
    return " ".join(f"{x:.6g}" for x in v)


def rpy_z_to(d):
    """rpy that turns a cylinder's z axis onto direction d."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0])
    return (0.0, pitch, yaw)


def inertial(mass, size=(0.05, 0.05, 0.05)):
    x, y, z = size
    ixx, iyy, izz = (mass / 12 * (y * y + z * z), mass / 12 * (x * x + z * z), mass / 12 * (x * x + y * y))
    return (f'<inertial><mass value="{mass:.6g}"/><inertia ixx="{ixx:.3g}" ixy="0" ixz="0" iyy="{iyy:.3g}" '
            f'iyz="0" izz="{izz:.3g}"/></inertial>')


def capsule(a, b, radius, color, collide=False):
    """A cylinder from a to b (link frame), as visual and optionally collision."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    mid, length = (a + b) / 2, float(np.linalg.norm(b - a))
    geom = f'<origin xyz="{fmt(mid)}" rpy="{fmt(rpy_z_to(b - a))}"/><geometry><cylinder radius="{radius}" length="{length:.5g}"/></geometry>'
    out = f'<visual>{geom}<material name="c{color}"><color rgba="{fmt(color)}"/></material></visual>'
    if collide:
        out += f"<collision>{geom}</collision>"
    return out


def box(center, size, color, collide=False):
    geom = f'<origin xyz="{fmt(center)}"/><geometry><box size="{fmt(size)}"/></geometry>'
    out = f'<visual>{geom}<material name="c{color}"><color rgba="{fmt(color)}"/></material></visual>'
    if collide:
        out += f"<collision>{geom}</collision>"
    return out


def sphere(center, radius, color):
    geom = f'<origin xyz="{fmt(center)}"/><geometry><sphere radius="{radius}"/></geometry>'
    return f'<visual>{geom}<material name="c{color}"><color rgba="{fmt(color)}"/></material></visual>'


def link(name, mass, body=""):
    return f'<link name="{name}">{inertial(mass)}{body}</link>'


def joint(name, kind, parent, child, xyz, axis=None, lower=0.0, upper=0.0, motor=None, rpy=(0, 0, 0)):
    s = f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>'
    if axis is not None:
        s += f'<axis xyz="{fmt(axis)}"/>'
    if motor is not None:
        s += f'<limit lower="{lower}" upper="{upper}" effort="{motor["effort"]:.4g}" velocity="{motor["velocity"]:.4g}"/>'
    return s + "</joint>"


def arm(side):
    """Links and joints of one arm, its end frame and its pointing finger."""
    sign = 1 if side == "l" else -1
    out, parent = [], "chest_link"
    # Visual segments in each child frame, towards the next joint's origin.
    for i, (jname, xyz, axis, lo, hi, motor, mass) in enumerate(LEFT_ARM):
        if side == "r":
            xyz = mirror(xyz)
            axis = (-axis[0], -axis[1], -axis[2]) if axis[1] != 0 else axis
            lo, hi = -hi, -lo
        child = f"{side}_arm_{jname}_link"
        nxt = LEFT_ARM[i + 1][1] if i + 1 < len(LEFT_ARM) else END_OFFSET
        nxt = mirror(nxt) if side == "r" else nxt
        body = ""
        if jname == "el_y":     # forearm: what could touch the keyboard, so it collides
            body = capsule((0, 0, 0), nxt, 0.035, WHITE, collide=True)
        elif jname == "wr_p":   # palm / hand, and its calibration marker
            body = box((0.06, sign * 0.045, 0.0), (0.10, 0.07, 0.05), GREY, collide=True)
            body += sphere(mirror(MARKER_CENTRE) if side == "r" else MARKER_CENTRE, MARKER_RADIUS,
                           MARKER_COLOUR[side])
        elif jname in ("sh_p2",):
            body = capsule((0, 0, 0), nxt, 0.04, WHITE)
        elif jname in ("sh_r", "wr_y"):
            body = box((0, 0, 0), (0.06, 0.06, 0.06), GREY)
        out.append(joint(f"{side}_arm_{jname}", "revolute", parent, child, xyz, axis, lo, hi, motor))
        out.append(link(child, mass, body))
        if jname == "wr_p":     # a frame at the marker's centre, for forward kinematics
            centre = mirror(MARKER_CENTRE) if side == "r" else MARKER_CENTRE
            out.append(joint(f"{side}_marker", "fixed", child, f"{side}_marker_link", centre))
            out.append(link(f"{side}_marker_link", 1e-4))
        parent = child
    end = f"{side}_arm_end_link"
    off = END_OFFSET if side == "l" else mirror(END_OFFSET)
    out.append(joint(f"{side}_arm_end", "fixed", parent, end, off))
    # The stylus body up to the press actuator, along end x.
    out.append(link(end, 0.05, capsule((0, 0, 0), (FINGER_LENGTH - 0.015, 0, 0), FINGER_RADIUS, GREY, collide=False)))
    # Press actuator: prismatic along end x; its child carries the tip (sphere) and the last 15 mm.
    press = f"{side}_finger_link"
    out.append(joint(f"{side}_finger_press", "prismatic", end, press, (FINGER_LENGTH - 0.015, 0, 0), (1, 0, 0),
                     0.0, PRESS_STROKE, {"effort": PRESS_FORCE, "velocity": PRESS_SPEED}))
    tip_geom = f'<origin xyz="0.015 0 0"/><geometry><sphere radius="{TIP_RADIUS}"/></geometry>'
    out.append(f'<link name="{press}">{inertial(0.01, (0.02, 0.01, 0.01))}'
               + capsule((0, 0, 0), (0.015, 0, 0), TIP_RADIUS, ORANGE)
               + f'<visual>{tip_geom}<material name="tip"><color rgba="{fmt(ORANGE)}"/></material></visual>'
               + f"<collision>{tip_geom}</collision></link>")
    # Tip frames: at rest (the IK target, fixed to the hand) and on the moving finger (the pressing point).
    out.append(joint(f"{side}_tip_rest", "fixed", end, f"{side}_tip_rest_link", (FINGER_LENGTH + TIP_RADIUS, 0, 0)))
    out.append(link(f"{side}_tip_rest_link", 1e-4))
    out.append(joint(f"{side}_tip", "fixed", press, f"{side}_tip_link", (0.015 + TIP_RADIUS, 0, 0)))
    out.append(link(f"{side}_tip_link", 1e-4))
    return out


def build() -> str:
    parts = ['<?xml version="1.0"?>', "<!-- Generated by robots/thormang3/make_urdf.py: edit that, not this. -->",
             '<robot name="thormang3_typist">']
    parts.append(link("pelvis_link", 6.869, box((-0.01, 0, 0.05), (0.16, 0.28, 0.16), GREY)))
    parts.append(joint("torso_y", "revolute", "pelvis_link", "chest_link", (0, 0, 0.1705), (0, 0, 1), -1.885, 1.885, H54))
    parts.append(link("chest_link", 5.383, box((-0.01, 0, 0.12), (0.20, 0.30, 0.24), WHITE)))
    parts += arm("l") + arm("r")
    parts.append(joint("head_y", "revolute", "chest_link", "head_y_link", (0, 0, 0.229), (0, 0, 1), -1.5708, 1.5708, H42))
    parts.append(link("head_y_link", 0.087, box((0, 0, 0.02), (0.05, 0.05, 0.04), GREY)))
    parts.append(joint("head_p", "revolute", "head_y_link", "head_p_link", (0, -0.045, 0.039), (0, 1, 0), -1.5708, 1.5708, H42))
    parts.append(link("head_p_link", 0.724, box((0.0, 0.045, 0.05), (0.10, 0.16, 0.10), WHITE)))
    # Head camera (Logitech C920), optical frame: z forward, x right, y down.
    parts.append(joint("cam", "fixed", "head_p_link", "cam_link", (0.0682, 0.045, 0.056), rpy=(-math.pi / 2, 0, -math.pi / 2)))
    parts.append(link("cam_link", 1e-4))
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


if __name__ == "__main__":
    out = HERE / "thormang3.urdf"
    out.write_text(build())
    print(f"wrote {out}")
