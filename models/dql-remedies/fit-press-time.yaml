# DQL from the fit start: press state, steps used (the 30th step a terminal).
start: fit
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
double_q: false
reward_clip: null
huber: false
