n_step: 3
start: fit                  # as configs/hddpg.yaml was when this ran
eval_every: 250
