# The paper's HDDPG with one remedy, TD3's clipped double Q (twin critics, target-policy smoothing,
# delayed actor updates): everything else as configs/hddpg.yaml. The best of the three remedies tried one
# at a time (README, "Remedies"); it still learns to press where it starts.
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
reward_scale: 1.0           # Eq. 8 as it is (paper); the 1 mm maximum is 100
progress_reward: 0.0        # per cm each fingertip truly closes on its key in a step (0: Eq. 8 alone, the paper's)
together_bonus: 1.0         # Eq. 8's "+1" for pressing with both arms in one step (paper; an experiment's setting)
warmup_steps: 300           # random-noise steps before the first update
updates_per_step: 1         # paper: one update per step
channels: 1                 # Table 2: 98 features after flattening = one channel
critic_hidden: 64
twin_q: true                # TD3: the remedy (the paper's DDPG: off)
policy_delay: 2
target_noise: 0.2
target_noise_clip: 0.5
augment_shift: 0            # DrQ random shift in cells (off: the paper's)
n_step: 1                   # one-step targets (the paper's)
asymmetric_critic: false    # critic on the simulator's truth (off: the paper's)
demo_fraction: 0.0          # episodes a teacher on the true keys drives, into the replay (off: the paper's)
eval_every: 250             # greedy evaluation on held-out scenes every this many episodes
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
