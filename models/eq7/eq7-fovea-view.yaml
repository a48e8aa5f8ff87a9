# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, on a state
# with the whole view beside the two foveas ("fovea-view"): on "fovea" alone the right arm ended 42% of
# the late training episodes without its key (the left 17%): the fovea of 'L' on a desktop keyboard shows
# keys but no end of the board, so which of them is 'L' is the whole view's to say.
start: eq7
episodes: 1000
observation: fovea-view
