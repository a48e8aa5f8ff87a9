# The paper's HDDPG from Eq. 7's starts (models/eq7/eq7.yaml) with one change: the progress reward
# (learning/reward.py: 2.5 per cm each fingertip truly closes on its key, so that every step towards
# the keys is worth more than pressing at once; benchmarks/eq8_valley.py --progress 2.5).
start: eq7
episodes: 1000
eval_every: 100
progress_reward: 2.5
