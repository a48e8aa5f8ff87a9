# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, on a fovea
# centred on the fingertip the camera sees ("fovea-seen"), learning the teacher's moves and presses as
# eq7-fovea.yaml does: what the seen centre alone is worth, beside eq7-fovea-seen-offset.yaml.
start: eq7
episodes: 1000
observation: fovea-seen
