# The first try: Eq. 8's own both-arm term (with the 0.2 mm clamp), no TD3+BC
reward_per_arm: false
bc_weight: 0.0
