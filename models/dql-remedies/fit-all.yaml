# DQL from the fit start with every remedy (press state, steps used, Double DQN, rewards clipped at 1, Huber).
start: fit
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
