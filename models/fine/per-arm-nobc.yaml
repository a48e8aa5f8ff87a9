# The fourth: both arms' terms summed, no TD3+BC, twice the actor's learning rate
bc_weight: 0.0
actor_lr: 0.0002
