# typist's HDDPG with the remedies: the paper's state and Table 2's actor shape (16 channels wide), an
# asymmetric critic on the simulator's truth (training only), TD3's twin critics, DrQ's random shift.
agent: ddpg
agent: ddpg
observation: hddpg          # paper: CAE code x ROI mask
start: fit                  # typist: Eq. 7 ("eq7") leaves laptops 50-70 mm off, out of 30 x 2 mm reach
randomize: true             # looks, light, camera mounting, noise (perception issue)
yaw_range_deg: 5.0          # paper
episodes: 1000              # paper: 14,000 (see the model cards for what 1000 reached)
max_steps: 30               # paper
replay_size: 10000          # paper
batch_size: 64              # paper
actor_lr: 0.0004            # paper
critic_lr: 0.002            # paper
gamma: 0.98                 # paper
tau: 0.005                  # soft target updates (paper: soft, value not given)
noise_sigma: 0.3            # Eq. 5: Gaussian exploration noise on the actor's action ...
noise_decay: 0.999          # ... multiplied by r_d after every episode ...
noise_min: 0.05             # ... down to this floor
reward_scale: 0.01          # as in its one run: R / 100 (the paper's agents: 1.0)
progress_reward: 0.0        # per cm each fingertip truly closes on its key in a step (0: Eq. 8 alone, the paper's)
together_bonus: 1.0         # Eq. 8's "+1" for pressing with both arms in one step (paper; an experiment's setting)
warmup_steps: 300           # random-noise steps before the first update
updates_per_step: 4          # four updates per environment step (paper: one)
channels: 16                # Table 2's layers, 16 channels each (1 in the paper)
critic_hidden: 256
twin_q: true                # TD3: clipped double Q, target smoothing, delayed actor
policy_delay: 2
target_noise: 0.2
target_noise_clip: 0.5
augment_shift: 1             # DrQ: random shift by up to one cell
n_step: 1                   # one-step targets (the paper's)
asymmetric_critic: true     # the critic learns on the truth; the actor sees the camera only
demo_fraction: 0.0          # episodes a teacher on the true keys drives, into the replay (off: the paper's)
eval_every: 250             # greedy evaluation on held-out scenes every this many episodes
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
