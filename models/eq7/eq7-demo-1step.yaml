# The paper's setting (Eq. 7's starts, eq7.yaml) with one change: a quarter of the training episodes
# are demonstrations, driven by a teacher that walks each fingertip onto its true key (the simulator's
# truth, a training label only), their transitions in the replay beside the agent's own.
start: eq7
episodes: 1400
eval_every: 200
demo_fraction: 0.25
