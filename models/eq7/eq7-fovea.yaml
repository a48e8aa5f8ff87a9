# typist's fovea student (DAgger, configs/fovea.yaml: a teacher on the true keys during training only)
# from the paper's Eq. 7 start points: does a state that shows the keys under each fingertip learn the
# walk that the whole view does not?
start: eq7
episodes: 1000
