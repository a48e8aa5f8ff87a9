# The second: Eq. 8's own both-arm term, TD3+BC's regulariser
reward_per_arm: false
