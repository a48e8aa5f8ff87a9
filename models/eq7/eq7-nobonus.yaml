# The paper's HDDPG from Eq. 7's starts (models/eq7/eq7.yaml) with one change: Eq. 8 without its "+1"
# for pressing with both arms in one step.
start: eq7
episodes: 600
eval_every: 100
together_bonus: 0.0
