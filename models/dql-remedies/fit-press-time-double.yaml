# DQL from the fit start: press state, steps used, Double DQN.
start: fit
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
reward_clip: null
huber: false
