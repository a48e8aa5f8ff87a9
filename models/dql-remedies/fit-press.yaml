# DQL from the learned box's fit start with the press state alone (the first remedy).
start: fit
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
time_state: false
double_q: false
reward_clip: null
huber: false
