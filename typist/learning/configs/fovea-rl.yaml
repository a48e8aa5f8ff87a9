# typist's fovea-rl: reinforcement learning on the "fovea" state (per arm, the camera's pixels around its
# fingertip). DDPG with the remedies (TD3's twin critics, DrQ's shift) and an asymmetric critic that
# learns on the simulator's truth during training only; the actor, the only part shipped, sees the
# camera alone. It starts from the DAgger student's actor (models/fovea.pt) and improves it on Eq. 8.
agent: ddpg
observation: fovea
start: fit                  # the learned detector's box, the layout's case fitted to it
randomize: true
yaw_range_deg: 5.0
episodes: 500
max_steps: 30               # paper
replay_size: 10000          # paper
batch_size: 64              # paper
actor_lr: 0.0001            # typist: a tenth of the paper's, to refine rather than relearn
critic_lr: 0.001
gamma: 0.98                 # paper
tau: 0.005
noise_sigma: 0.15           # Eq. 5's Gaussian noise, smaller: the start policy already servos
noise_decay: 0.998
noise_min: 0.05
reward_scale: 0.01          # Eq. 8 / 100: the 1 mm maximum is 1 for the critic's regression
progress_reward: 0.0        # per cm each fingertip truly closes on its key in a step (0: Eq. 8 alone, the paper's)
together_bonus: 1.0         # Eq. 8's "+1" for pressing with both arms in one step (paper; an experiment's setting)
warmup_steps: 300
updates_per_step: 1
channels: 16                # the student's actor: Table 2's layers, 16 channels, one hidden layer
hidden: 256
critic_hidden: 256
twin_q: true                # TD3: clipped double Q, target smoothing, delayed actor
policy_delay: 2
target_noise: 0.1
target_noise_clip: 0.3
augment_shift: 3            # DrQ: random shift by up to 3 pixels (both arms' images alike)
n_step: 1
asymmetric_critic: true     # the critic learns on the truth; the actor sees the camera only
demo_fraction: 0.0          # episodes a teacher on the true keys drives, into the replay (off: the paper's)
init_actor: fovea.pt        # start from this policy's actor (a file in models/); empty: from scratch
actor_warmup_updates: 2000  # the critic learns alone first
bc_weight: 2.5              # TD3+BC: the actor stays near the replay's actions (0: plain TD3)
full_press: true            # a press is a yes/no decision at full force, as the student's
eval_every: 100
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
