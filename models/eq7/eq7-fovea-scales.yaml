# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, on a state
# with each arm's fovea at two scales ("fovea-scales"): on "fovea" alone (3 mm a pixel) the student says
# "press" on 2.9% of the states where its teacher moves, fitted or not (eq7-fovea-upd3000.yaml): 2.5 mm
# and 5 mm from a key's centre look alike there. The fine fovea (1.5 mm a pixel) is for that decision.
start: eq7
episodes: 1000
observation: fovea-scales
