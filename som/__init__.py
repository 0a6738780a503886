"""Kohonen self-organising maps and the qualitative adaptive reward (QARL, eqs. (1)-(2), (4)-(6)).

Pure numpy: no pybullet.
"""

from .config import DECAYS, INITS, NEIGHBOURHOODS, SOMConfig
from .map import SOM, nearest_neurons
from .reward import AdaptiveReward, RewardScale

__all__ = [
    "SOM",
    "SOMConfig",
    "AdaptiveReward",
    "RewardScale",
    "nearest_neurons",
    "DECAYS",
    "NEIGHBOURHOODS",
    "INITS",
]
