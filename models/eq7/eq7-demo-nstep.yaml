# The paper's setting (Eq. 7's starts) with DDPGfD's two changes: a quarter of the training episodes
# are demonstrations (a teacher on the simulator's true keys), and 10-step returns, so a demonstration's
# reward reaches the states where it began instead of bootstrapping from the actor's press-at-once.
start: eq7
episodes: 1400
eval_every: 200
demo_fraction: 0.25
n_step: 10
