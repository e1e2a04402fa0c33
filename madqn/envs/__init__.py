"""Standard RL environments: ``continuum_tracking_v0`` (PettingZoo parallel and Gymnasium).

``import madqn`` calls :func:`register`, so ``gymnasium.make("madqn/ContinuumTracking-v0",
**kwargs)`` works; the env modules themselves are imported only when used.
"""

from __future__ import annotations

ENV_ID = "madqn/ContinuumTracking-v0"


def register() -> None:
    """Register :data:`ENV_ID` with gymnasium (idempotent)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(ENV_ID,
                           entry_point="madqn.envs.continuum_tracking_v0:ContinuumTrackingEnv")
