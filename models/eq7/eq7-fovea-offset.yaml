# typist's fovea student (DAgger, configs/fovea.yaml) from the paper's Eq. 7 start points, learning
# where its key is instead of what to do (learning/distill.py, offset_range_mm): the teacher's move is a
# full step until 2.5 mm from the key and then none, so the fovea student learns no distance under a
# step and guesses its press (it says "press" on 2.9% of the states where its teacher moves, however
# well fitted: eq7-fovea-upd3000.yaml). Here it learns the key's offset, smooth through the press, and
# presses where its estimate is within the teacher's 2.5 mm. 16 mm: full steps beyond, the estimate's
# precision spent near the key.
start: eq7
episodes: 1000
offset_range_mm: 16.0
