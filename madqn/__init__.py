"""Shielded multiagent DQN control of a cable-driven continuum manipulator.

Importing the package registers the gymnasium environment ``"madqn/ContinuumTracking-v0"``.
"""

from madqn.plant import Observation, Plant, make_plant

__all__ = ["Observation", "Plant", "make_plant"]
__version__ = "0.1.0"
