# The paper's HDDPG (its hyperparameters) from Eq. 7's starts on a state that shows the keys under each
# fingertip ("fovea"), with a critic on the simulator's truth (training only: the image critic takes one
# channel), a quarter of the episodes demonstrations and 10-step returns; 20 updates per environment step.
observation: fovea
start: eq7
episodes: 600                # stopped after 200
eval_every: 100
channels: 16
asymmetric_critic: true
demo_fraction: 0.25
n_step: 10
updates_per_step: 20
