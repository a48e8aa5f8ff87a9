# Resumed from eq7-hddpg-fovea-progress10.yaml's checkpoint at episode 600 with four updates per environment step.
# HDDPG from Eq. 7's starts on a state that shows the key under each fingertip the camera sees
# ("fovea-seen", as the DAgger students), with a critic on the simulator's truth (training only) and
# the progress reward (10 per cm closed: a 2 mm step of both arms at their keys earns 4, pressing at once about 1); the paper's hyperparameters otherwise.
observation: fovea-seen
start: eq7
episodes: 1200
eval_every: 100
channels: 16
asymmetric_critic: true
progress_reward: 10.0
updates_per_step: 4
