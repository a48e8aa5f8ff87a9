# An experiment (issue 14, item 4): RL fine-tuning of the shipped HDDPG from the start `typist calibrate`
# gives it, with a reward that tells presses under 1 mm apart. typist's Eq. 8 clamps every distance
# below 1 mm to 1 mm, and 57% of the closed loop's presses from that start land within 1 mm (both arms
# in 38% of scenes): there the reward is flat, and no agent can be paid for pressing closer than the
# closed loop. Here the clamp is at 0.2 mm, the critic learns on the true fingertips (the actor still
# sees only the camera), and TD3's twin critics judge small moves. Tried, not shipped: models/fine/README.md.
agent: ddpg
observation: hddpg          # paper: CAE code x ROI mask
start: calibrated           # the start `typist calibrate` hands its policy
randomize: true
yaw_range_deg: 5.0          # paper
episodes: 300
max_steps: 30               # paper
replay_size: 10000          # paper
batch_size: 64              # paper
actor_lr: 0.0001            # a quarter of the paper's: refine, do not relearn
critic_lr: 0.001
gamma: 0.98                 # paper
tau: 0.005
noise_sigma: 0.1            # 0.2 mm of exploration on each move (the start is about 0.9 mm off)
noise_decay: 0.995
noise_min: 0.03
reward_scale: 0.01          # Eq. 8 / 100: a press 1 mm off earns 1 per arm, 0.2 mm off 25
reward_min_distance_mm: 0.2 # Eq. 8's clamp (typist's: 1.0)
reward_per_arm: true        # both arms' terms summed: with the finer clamp, Eq. 8's 1 / (dl^2 + dr^2) paid pressing
                            # apart up to twice as much, and one arm stopped pressing by episode 69 (the image
                            # does not show which arm has pressed), with TD3+BC's regulariser and without
progress_reward: 0.0
together_bonus: 1.0         # paper
warmup_steps: 64            # one batch: the episodes are about one step long
updates_per_step: 8         # one transition per episode: more updates per transition
channels: 1                 # Table 2's actor, as hddpg.pt
critic_hidden: 64
twin_q: true
policy_delay: 2
target_noise: 0.05
target_noise_clip: 0.1
augment_shift: 0
n_step: 1
asymmetric_critic: true     # the critic learns on the truth during training only ...
critic_truth: teacher_state # ... the true fingertips' offsets from their keys (critic_state: the believed ones)
demo_fraction: 0.0
init_actor: hddpg.pt        # start from the shipped HDDPG, which presses where the closed loop leaves it
actor_warmup_updates: 400   # the critic learns alone first
bc_weight: 2.5              # TD3+BC: the actor stays near the replay's actions
full_press: false
eval_every: 100
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
