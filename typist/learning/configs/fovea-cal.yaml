# typist's fovea-cal: the last millimetre. A camera-only student (Table 2's actor, 16 channels, one
# hidden layer) on the "fovea-fine" state (per arm, the camera's full-resolution pixels around the
# fingertip: the key's own edges beside it), from the start `typist calibrate` gives its policy (the
# closed-loop start), taught by a teacher that reads where each fingertip truly is and where its key
# truly lies, during training only (DAgger, as for fovea). Not reinforcement learning; see
# learning/distill.py. An experiment, not shipped: it does not beat the closed loop it starts from
# (docs/learning.md, "A learned last millimetre").
agent: distill
observation: fovea-fine
start: calibrated           # calibrate.aim_reference_presses: camera, table, keyboard, closed-loop start
randomize: true
yaw_range_deg: 5.0
episodes: 300
max_steps: 30               # paper
step_mm: 2.0                # the paper's step
press_tolerance_mm: 0.5     # the teacher presses once the fingertip is this close to the key's centre
teacher_state: teacher_state   # the true fingertips (the believed ones carry the encoders' errors)
views_per_start: 16         # states labelled around each start (fingertips displaced at random) ...
views_radius_mm: 4.0        # ... up to this far: about twice the closed-loop start's error
channels: 16
hidden: 256
lr: 0.001
weight_decay: 0.0001
augment_shift: 3            # random shift of the states by up to 3 pixels (both arms' images alike)
batch_size: 64
episodes_per_iteration: 30  # DAgger: episodes gathered between two trainings of the student
updates_per_iteration: 600  # mini-batch updates of the student after each iteration
beta_decay: 0.8             # the teacher's share of the steps: 1, 0.8, 0.64, ...
press_weight: 1.0
press_pos_weight: 5.0       # a press is about one state in six (the start's views are mostly moves)
eval_every: 100
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
