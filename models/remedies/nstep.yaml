n_step: 3
