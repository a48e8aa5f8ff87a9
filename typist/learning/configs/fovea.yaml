# typist's policy: a camera-only student (Table 2's actor, 16 channels, on the "fovea" state: the
# camera's pixels around each fingertip) taught by a teacher that reads the true key positions during
# training only (DAgger). Not reinforcement learning; see learning/distill.py.
agent: distill
observation: fovea
start: fit                  # the learned detector's box, the layout's case fitted to it
randomize: true
yaw_range_deg: 5.0
episodes: 1000
max_steps: 30
step_mm: 2.0                # the paper's step
press_tolerance_mm: 2.5     # the teacher presses once the fingertip is this close to the key's centre
channels: 16
hidden: 256                 # one hidden layer before the output (Table 2 has none)
lr: 0.001
weight_decay: 0.0001
augment_shift: 3            # random shift of the states by up to 3 pixels (both arms' images alike)
batch_size: 64
episodes_per_iteration: 50  # DAgger: episodes gathered between two trainings of the student
updates_per_iteration: 800  # mini-batch updates of the student after each iteration
beta_decay: 0.8             # the teacher's share of the steps: 1, 0.8, 0.64, ...
press_weight: 1.0
press_pos_weight: 4.0       # a press is one state in ten: weigh its label up
offset_range_mm: 0.0        # > 0: learn where the key is (its offset over this range), not what to do
travel_input: false         # true: the student also takes how far each fingertip has come from its start
eval_every: 100
eval_per_keyboard: 8
test_per_keyboard: 16       # after training: the shipped policy on fresh scenes, never picked on (0: none)
test_ceiling: true          # and the true-key policy on the same scenes: their ceiling
checkpoint_every: 100
