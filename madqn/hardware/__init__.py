"""Hardware link: wire protocol, robot server and the RemotePlant client (DESIGN section 7).

See docs/hardware-protocol.md for the protocol and docs/hardware.md for usage.
"""

from madqn.hardware.client import RemoteError, RemotePlant
from madqn.hardware.protocol import PROTOCOL_VERSION
from madqn.hardware.server import PlantRobot, Reading, Robot, RobotServer

__all__ = ["PROTOCOL_VERSION", "PlantRobot", "Reading", "RemoteError", "RemotePlant", "Robot",
           "RobotServer"]
