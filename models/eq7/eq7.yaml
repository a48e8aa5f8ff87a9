# The paper's own setting: Eq. 7's start points from the learned detector's box.
start: eq7
episodes: 1000
eval_every: 250
