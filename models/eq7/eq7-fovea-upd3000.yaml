# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, trained
# harder on what it gathers: 3000 mini-batch updates after each iteration instead of 800. The student
# of eq7-fovea-view.yaml, on its own 22,655 training states at the end, said "press" on 2.9% of the
# states where its teacher said move (about one arm-episode in three pressing early, 5-10 mm off) and
# on 62.5% of those where the teacher pressed: it does not fit what it has.
start: eq7
episodes: 1000
updates_per_iteration: 3000
