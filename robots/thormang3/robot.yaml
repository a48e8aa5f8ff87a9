# typist's THORMANG3: what the software needs to know about the robot besides the URDF.
# Frames: the base frame is pelvis_link (x forward, y left, z up; REP-103), fixed 0.723 m above the floor.
urdf: thormang3.urdf
base_height_m: 0.723          # pelvis above the floor (the manipulation module's frame offset)

arms:
  left:
    joints: [l_arm_sh_p1, l_arm_sh_r, l_arm_sh_p2, l_arm_el_y, l_arm_wr_r, l_arm_wr_y, l_arm_wr_p]
    end_frame: l_arm_end_link       # the finger points along this frame's x axis
    tip_frame: l_tip_rest_link      # pressing point with the press actuator retracted (the IK target)
    press_joint: l_finger_press
    press_tip_frame: l_tip_link     # pressing point on the moving finger
  right:
    joints: [r_arm_sh_p1, r_arm_sh_r, r_arm_sh_p2, r_arm_el_y, r_arm_wr_r, r_arm_wr_y, r_arm_wr_p]
    end_frame: r_arm_end_link
    tip_frame: r_tip_rest_link
    press_joint: r_finger_press
    press_tip_frame: r_tip_link
torso_joint: torso_y
head_joints: [head_y, head_p]

finger:
  length_m: 0.064            # end frame -> tip point at rest (make_urdf.py: FINGER_LENGTH + TIP_RADIUS)
  tip_radius_m: 0.004
  press_stroke_m: 0.025      # the press actuator's travel
  press_speed_m_s: 0.25
  press_force_n: 2.0         # force cap: keys (about 0.5 N actuation) never pass their stop
  tip_rgb: [0.95, 0.45, 0.1] # the last 15 mm and the tip ball are orange (make_urdf.py): the camera finds them

# Calibration markers: a ball on the back of each hand (make_urdf.py), shown to the head camera at known
# poses to measure the camera's true mounting (typist.camera_calibration).
markers:
  radius_m: 0.010
  left: {frame: l_marker_link, rgb: [0.95, 0.1, 0.8]}     # magenta
  right: {frame: r_marker_link, rgb: [0.1, 0.6, 1.0]}     # sky blue

# Where the hands show their markers to the head camera for its self-calibration: left fingertip
# points (x, y in the base frame, height above the table as set up); the right arm takes the mirrored
# point of the next entry, so the two arms spread differently. All put the balls inside the camera's
# view; the lowest is 60 mm over the table, clear of any keyboard's keys (25 mm) even on a table 20 mm
# higher than set up.
camera_calibration_tips:
  - [0.18, 0.07, 0.06]
  - [0.26, 0.20, 0.06]
  - [0.34, 0.13, 0.06]
  - [0.40, 0.07, 0.06]
  - [0.18, 0.18, 0.10]
  - [0.26, 0.07, 0.10]
  - [0.34, 0.18, 0.10]
  - [0.30, 0.12, 0.08]
  - [0.18, 0.13, 0.14]
  - [0.26, 0.16, 0.14]
  - [0.30, 0.07, 0.14]
  - [0.22, 0.10, 0.12]
  - [0.26, 0.12, 0.18]       # four more, higher and wider: depths 0.22-0.38 m, separating the
  - [0.38, 0.14, 0.10]       # joints' zero offsets from the camera's mounting a little better
  - [0.24, 0.04, 0.16]
  - [0.36, 0.20, 0.06]

camera:                      # Logitech C920 head camera, cam_link (optical: z forward, x right, y down)
  frame: cam_link
  width: 640
  height: 480
  hfov_deg: 80.0             # thormang3.gazebo: 1.3962634 rad
  # Principal point (px, pixel centres at integer coordinates), as the camera's intrinsic calibration
  # gives it. For the simulated camera it was measured: PyBullet's renderer draws every point
  # 1.03 px higher than an ideal pinhole centred at (320, 240) (spread 0.09 px over 24 points).
  principal_point_px: [320.0, 238.97]
  near_m: 0.05
  far_m: 3.0

# Joint speed limits: the Dynamixel-Pro motors' continuous speed from the ROBOTIS e-manual
# (H54-100-S500-R in shoulders, elbow and torso: 29.2 rev/min; H42-20-S300-R in wrists and head:
# 29.2 rev/min), i.e. 3.06 rad/s. Acceleration is typist's own choice (gentle, for a 5 kg arm).
limits:
  velocity_rad_s: 3.06
  acceleration_rad_s2: 20.0
  # Safety box for fingertip targets, base frame (m): nothing outside it is ever commanded.
  workspace_min: [0.05, -0.55, -0.30]
  workspace_max: [0.60, 0.55, 0.30]

# Natural arm posture (elbows down, hands forward) that the IK is gently pulled towards, and the
# home pose: hands hovering beside the keyboard area, outside the camera's view of it.
# Right arm values mirror the left (q_right = -q_left, FACTS.md).
posture_left: {l_arm_sh_p1: 0.3, l_arm_sh_r: 1.1, l_arm_sh_p2: 0.0, l_arm_el_y: 0.9, l_arm_wr_r: 0.0, l_arm_wr_y: 0.0, l_arm_wr_p: -1.0}
home_tips:
  left: [0.16, 0.33, -0.02]
  right: [0.16, -0.33, -0.02]
head_pose: {head_y: -0.1, head_p: 1.19}    # looking down at the keyboard area of the table

# The workplace as measured once when the robot is set up at its table (the paper measures the table
# with the robot's LiDAR and sets the arms' height above it once). The learned detector gives only an
# image box, so it needs this plane to place points on the keyboard.
setup:
  table_z_m: -0.16            # table top, base frame (the simulator's table is built at this height)
