augment_shift: 1
