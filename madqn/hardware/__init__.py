"""Hardware link: wire protocol, robot server, robot driver interface, security and the
RemotePlant client (DESIGN section 7).

See docs/hardware-protocol.md for the protocol and docs/hardware.md for usage. Names are
imported on first use, so that ``python -m madqn.hardware.server`` (the command line) does
not find its module imported before it runs (runpy's warning).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "PROTOCOL_VERSION": "madqn.hardware.protocol",
    "RemoteError": "madqn.hardware.errors",
    "RemotePlant": "madqn.hardware.client",
    "RobotStopped": "madqn.hardware.errors",
    "AuthGate": "madqn.hardware.security",
    "InsecureBind": "madqn.hardware.security",
    "PlantRobot": "madqn.hardware.driver",
    "Reading": "madqn.hardware.driver",
    "Robot": "madqn.hardware.driver",
    "RobotServer": "madqn.hardware.serving",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'madqn.hardware' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
