# The paper's DQL baseline: deep Q-learning on the raw frame with the discretised actions
# (each arm: stay, +-x, +-y, press; 36 joint actions), epsilon-greedy, a target network.
agent: dql
observation: pixels         # paper: no CAE for the baselines
start: calibrated           # typist: the start `typist calibrate` gives it, as hddpg trains (fit: the learned box's)
randomize: true
yaw_range_deg: 5.0
episodes: 400               # paper: 14,000 (see the model card for what 400 reached)
max_steps: 30
replay_size: 10000          # paper
batch_size: 64              # paper
critic_lr: 0.0005           # the Q-network's learning rate
gamma: 0.98                 # paper
tau: 0.005                  # target network: soft updates
epsilon: 1.0                # epsilon-greedy, multiplied by epsilon_decay after every episode
epsilon_decay: 0.99         # paper-like 0.998 over 14,000 episodes; 0.99 reaches the floor within 400
epsilon_min: 0.05
reward_scale: 1.0           # Eq. 8 as it is (paper); the 1 mm maximum is 100
progress_reward: 0.0        # per cm each fingertip truly closes on its key in a step (0: Eq. 8 alone, the paper's)
together_bonus: 1.0         # Eq. 8's "+1" for pressing with both arms in one step (paper; an experiment's setting)
warmup_steps: 300
updates_per_step: 1
channels: 1
critic_hidden: 64
n_step: 1
press_state: true          # typist: the Q-network sees which arm has pressed (models/dql.md: without it, 0%)
time_state: true           # typist: and the fraction of the 30 steps used
double_q: true             # typist: Double DQN's target
reward_clip: 1.0           # Mnih et al. 2015: rewards clipped at 1 (null: Eq. 8 as it is)
huber: true                # Mnih et al. 2015: the TD error's gradient clipped at 1
eval_every: 100
eval_per_keyboard: 8
test_per_keyboard: 16
test_ceiling: true
checkpoint_every: 100
