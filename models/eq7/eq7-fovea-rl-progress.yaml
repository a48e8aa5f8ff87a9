# typist's fovea-rl (configs/fovea-rl.yaml: TD3's remedies, a critic on the simulator's truth, TD3+BC)
# from Eq. 7's starts, from scratch, on the fingertip the camera sees ("fovea-seen"), with a quarter of
# the episodes a teacher's demonstrations and the progress reward (10 per cm closed, before the
# config's Eq. 8 / 100).
start: eq7
observation: fovea-seen
episodes: 600
init_actor: ""
demo_fraction: 0.25
progress_reward: 10.0
