"""The client's errors of the hardware link: what the robot server answered."""

from __future__ import annotations


class RemoteError(RuntimeError):
    """The server answered with an ``error`` message; ``code`` is the protocol error code."""

    def __init__(self, code: str, message: str, fatal: bool):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.fatal = fatal
        self.stopped: dict | None = None  # the reply's stop report, if it carried one


class RobotStopped(RemoteError):
    """The server stopped the motors on its own (watchdog, driver fault) since the last
    command; ``stopped`` is the reply's report (``kind``, ``reason``, ``at_unix_s``,
    ``ago_s``, ``robot_t_s``). Nothing moved; ``reset()`` or ``home()`` goes on."""

    def __init__(self, where: str, stopped: dict):
        super().__init__("stopped", f"{where} stopped the motors {stopped.get('ago_s', 0):.3f} s "
                         f"before this reply (robot clock {stopped.get('robot_t_s')} s): "
                         f"{stopped.get('reason')}; call reset() or home() to go on (a "
                         "watchdog stop means this client stalled while commanding the robot: "
                         "send stop before long work, docs/hardware.md)", False)
        self.stopped = stopped
