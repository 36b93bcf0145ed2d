"""flexland: simulator of a flexible probe landing on a small body.

Subpackages: ``asteroid`` (shape models, gravity, surface), ``probe`` (chassis and discrete
shell), ``dynamics`` (simulator), ``envs`` (Gymnasium environment), ``viz`` (rerun logging).
"""

__version__ = "0.1.0"

import gymnasium as _gymnasium

#: the mean return at which FlexProbeLanding-v0 counts as solved (``spec.reward_threshold``). Measured on the
#: default env (``docs/results_ppo50.json``, 100 starts each): a settled episode returns 97.0-100.1 for the
#: committed policy and 69-105 for the passive probe (the drift term pays for ending nearer the site than the start,
#: and charges for ending farther), every other episode at most 3.6. 90 is the mean return of a controller that
#: settles 93% of its episodes at the policy's lowest settled return (0.93 x 97.0): the committed policy's mean,
#: 98.4, is above it, the passive probe's, 6.8, far below.
REWARD_THRESHOLD = 90.0

if "FlexProbeLanding-v0" not in _gymnasium.registry:  # importing twice (or reloading) registers once
    _gymnasium.register(id="FlexProbeLanding-v0", entry_point="flexland_env.envs.landing:FlexProbeLanding",
                        vector_entry_point="flexland_env.envs.vector:FlexProbeLandingVector",
                        reward_threshold=REWARD_THRESHOLD)
