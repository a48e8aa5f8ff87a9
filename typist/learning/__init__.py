"""Learning to press the reference keys: the Gymnasium environment and (next) the agents.

Importing this package registers `typist/ReferenceKeys-v0`; `gymnasium.make("typist.learning:typist/
ReferenceKeys-v0")` imports it for you.
"""
import gymnasium

ENV_ID = "typist/ReferenceKeys-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="typist.learning.env:ReferenceKeysEnv")
