# typist's fovea-rl (configs/fovea-rl.yaml: TD3 remedies, asymmetric critic on the truth, TD3+BC) from the
# paper's Eq. 7 start points, starting from the DAgger student trained from those starts.
start: eq7
episodes: 300
init_actor: ../data/eq7-fovea/fovea.pt   # relative to models/: the student that eq7-fovea.yaml's command writes
