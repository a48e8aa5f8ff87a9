# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points: the offset
# student (eq7-fovea-offset.yaml) on a fovea centred on the fingertip the camera sees ("fovea-seen")
# rather than where the robot believes it is. The offset student's failures on the held-out scenes were
# presses 8-16 mm off, most on the scenes whose camera error moves the believed fingertip 10-14 mm.
start: eq7
episodes: 1000
observation: fovea-seen
offset_range_mm: 16.0
