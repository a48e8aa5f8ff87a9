augment_shift: 1
start: fit                  # as configs/hddpg.yaml was when this ran
eval_every: 250
