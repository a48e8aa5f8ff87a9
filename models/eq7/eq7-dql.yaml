# The paper's own setting for DQL: Eq. 7's start points, 1000 episodes, the paper-like epsilon decay.
start: eq7
episodes: 1000
eval_every: 250
epsilon_decay: 0.998
