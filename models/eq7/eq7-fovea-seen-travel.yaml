# The seen-fingertip offset student (eq7-fovea-seen-offset.yaml) that also takes how far each fingertip
# has moved since its start (`travel_input`, the encoders' record). Its misses on fresh scenes were
# presses on a neighbour of the key, its estimate locked on that neighbour from the first steps
# (benchmarks/heldout_eval.py --episodes; the true-key policy reached those scenes): the keys in view
# look alike, and Eq. 7 puts each arm's start a few centimetres from its key in a direction of its own.
start: eq7
episodes: 1000
observation: fovea-seen
offset_range_mm: 16.0
travel_input: true
