"""Shielded multiagent DQN control of a cable-driven continuum manipulator.

Importing the package registers the gymnasium environment ``"madqn/ContinuumTracking-v0"``.
"""

from madqn.envs import register as _register_envs
from madqn.plant import Observation, Plant, make_plant

_register_envs()

__all__ = ["Observation", "Plant", "make_plant"]
__version__ = "0.1.0"
