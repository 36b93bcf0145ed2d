"""flexland: simulator of a flexible probe landing on a small body.

Subpackages: ``asteroid`` (shape models, gravity, surface), ``probe`` (chassis and discrete
shell), ``dynamics`` (simulator), ``envs`` (Gymnasium environment), ``viz`` (rerun logging).
"""

__version__ = "0.1.0"

import gymnasium as _gymnasium

if "FlexProbeLanding-v0" not in _gymnasium.registry:  # importing twice (or reloading) registers once
    _gymnasium.register(id="FlexProbeLanding-v0", entry_point="flexland_env.envs.landing:FlexProbeLanding",
                        vector_entry_point="flexland_env.envs.vector:FlexProbeLandingVector")
