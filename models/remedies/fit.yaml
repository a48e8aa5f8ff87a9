# The paper's HDDPG as it was trained before the calibrated start (the remedies' baseline).
start: fit
eval_every: 250
