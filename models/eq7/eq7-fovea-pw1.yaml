# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, its press
# label weighed as its move labels are (press_pos_weight 1 instead of 4). The weight of 4 was set for
# the `fit` starts, where an arm presses after about 5 steps; from Eq. 7's, after about 20, and an arm
# whose press comes a step early ends its episode on the wrong key, where one a step late costs a step.
start: eq7
episodes: 1000
press_pos_weight: 1.0
