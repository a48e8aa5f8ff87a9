# DQL from the fit start: press state, rewards clipped at 1, Huber (no steps used, no Double DQN).
start: fit
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
time_state: false
double_q: false
