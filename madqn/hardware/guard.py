"""The client's deadline guard: the robot holds, instead of faulting, while the client is slow.

While the client commands the robot (from a ``move`` or ``home`` reply until a ``stop``),
the server's watchdog stops the motors after ``watchdog_ms`` of silence and refuses moves
until a ``home``: a learner that takes 450 ms on a loaded machine would end the run. The
guard watches the same silence from the client side: when the next request has not gone
out ``budget_s`` after the last reply, it sends ``stop`` (the robot holds its pose, the
watchdog is disarmed) and the next ``move`` resumes. It changes no value a run computes:
the stop's reply is not used, so the steps are the same bits on a loaded machine as on an
idle one (docs/hardware-protocol.md, section 5).

:class:`Keeper` is the guard: a process of its own (:mod:`madqn.hardware.keeper`) on a
second, guard-only connection, so that it does not wait for the learner's interpreter
lock. :class:`StallGuard`, a thread, is the fallback for a server that takes no guard
connection. :class:`LinkTiming` keeps the link's timing: the longest silence while
commanded, every silence over :data:`LONG_SILENCE_S` and what ended it, the stalls, and
the periods between consecutive ``move`` requests (the commanded period and its jitter).
"""

from __future__ import annotations

import json
import logging
import os
import select
import subprocess
import sys
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# the guard's budget, s: under half the default 250 ms watchdog, and far over an idle
# machine's control step (a few ms), so an idle run sends no extra stop
STALL_S = 0.06
# at most this fraction of the server's watchdog
STALL_OF_WATCHDOG = 0.4
# silences while commanded over this are listed (each must end in a stop the guard sent)
LONG_SILENCE_S = 0.1


def stall_budget_s(watchdog_ms: float | None, stall_s: float = STALL_S) -> float:
    """The guard's budget for a server with ``watchdog_ms`` (None: unknown), s."""
    if watchdog_ms is None:
        return stall_s
    return min(stall_s, STALL_OF_WATCHDOG * float(watchdog_ms) / 1000.0)


# how much the guard's thread raises its scheduling priority where it may (Linux, nice)
PRIORITY_BOOST = 10


def boost_thread_priority(boost: int = PRIORITY_BOOST) -> int | None:
    """Lower this thread's nice value by ``boost`` (Linux: nice is per thread), so that a
    busy machine wakes it at its deadline; the new nice value, or None where the system
    does not allow it (no privilege: the guard then runs at the process's priority)."""
    try:
        tid = threading.get_native_id()
        nice = max(os.getpriority(os.PRIO_PROCESS, tid) - boost, -20)
        os.setpriority(os.PRIO_PROCESS, tid, nice)
        return nice
    except (OSError, AttributeError):
        return None


class StallGuard:
    """The fallback guard, a thread: calls ``on_stall(token)`` when ``budget_s`` passes after
    :meth:`arm` with no :meth:`disarm` or new :meth:`arm` in between.

    ``on_stall`` runs on the guard's thread; the caller checks under its own lock that
    ``token`` is still current (a request may have gone out meanwhile).
    """

    def __init__(self, budget_s: float, on_stall: Callable[[int], None], name: str = "guard"):
        if not budget_s > 0:
            raise ValueError(f"budget_s must be > 0 s, got {budget_s!r}")
        self.budget_s = float(budget_s)
        self._on_stall = on_stall
        self._cond = threading.Condition()
        self._deadline: float | None = None
        self._token = 0
        self._closed = False
        self._thread = threading.Thread(target=self._run, name=f"stall-{name}", daemon=True)
        self._thread.start()

    def arm(self, token: int) -> None:
        """A reply armed the robot's watchdog: stop it unless a request goes out in time."""
        with self._cond:
            self._deadline, self._token = time.monotonic() + self.budget_s, token
            self._cond.notify()

    def disarm(self) -> None:
        with self._cond:
            self._deadline = None

    def reports(self) -> list[tuple[int, float]]:
        """None to collect: ``on_stall`` records its stops itself."""
        return []

    def expect(self, token: int, allow_s: float) -> None:
        """A request is going out: nothing to stop until its reply (in this process)."""
        self.disarm()

    def close(self) -> None:
        with self._cond:
            self._closed, self._deadline = True, None
            self._cond.notify()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)

    def _run(self) -> None:
        boost_thread_priority()
        while True:
            with self._cond:
                while not self._closed and (self._deadline is None
                                            or time.monotonic() < self._deadline):
                    wait = None if self._deadline is None else self._deadline - time.monotonic()
                    self._cond.wait(wait)
                if self._closed:
                    return
                token, self._deadline = self._token, None
            self._on_stall(token)


KEEPER_SCRIPT = Path(__file__).with_name("keeper.py")
log = logging.getLogger("madqn.hardware.client")


def start_guard(link: dict, budget_s: float, on_stall: Callable[[int], None]
                ) -> Keeper | StallGuard:
    """The link keeper for a client's ``link`` keywords; a :class:`StallGuard` thread
    calling ``on_stall`` if the server takes no guard connection (logged)."""
    try:
        return Keeper(link, budget_s, float(link["connect_timeout_s"]))
    except ConnectionError as exc:
        log.warning("%s; a thread of this process guards the link instead (it waits for the "
                    "learner's interpreter lock)", exc)
        return StallGuard(budget_s, on_stall, f"{link['host']}:{link['port']}")


class Keeper:
    """The link keeper process (:mod:`madqn.hardware.keeper`) for one connection.

    ``link``: the client's link keywords (host, port, token, TLS, timeouts). Raises
    :class:`ConnectionError` if the keeper cannot open its guard connection within
    ``timeout_s`` (e.g. a server that takes no guard: its answer is in the message).
    """

    def __init__(self, link: dict, budget_s: float, timeout_s: float):
        self.budget_s = float(budget_s)
        self._proc = subprocess.Popen([sys.executable, str(KEEPER_SCRIPT)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
        self._in, self._out = self._proc.stdin.fileno(), self._proc.stdout.fileno()
        self._pending = b""
        # a client dropped without close() still ends its keeper and its pipes
        self._shutdown = weakref.finalize(self, _end_keeper, self._proc)
        try:
            self._send(json.dumps({**link, "budget_s": self.budget_s}))
            line = self._first_line(timeout_s)
        except OSError as exc:
            line = f"error {json.dumps(str(exc))}"
        if line != "ready":
            self.close()
            why = json.loads(line[6:]) if line.startswith("error ") else line or "no answer"
            raise ConnectionError(f"the link keeper could not guard the robot: {why}")
        os.set_blocking(self._out, False)

    def _send(self, line: str) -> None:
        os.write(self._in, line.encode() + b"\n")

    def _first_line(self, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        while b"\n" not in self._pending:
            wait = deadline - time.monotonic()
            if wait <= 0 or not select.select([self._out], [], [], wait)[0]:
                return ""
            chunk = os.read(self._out, 4096)
            if not chunk:
                return ""
            self._pending += chunk
        line, self._pending = self._pending.split(b"\n", 1)
        return line.decode().strip()

    def arm(self, token: int) -> None:
        """A reply armed the robot's watchdog (request number ``token``)."""
        self._write(f"a {token}")

    def expect(self, token: int, allow_s: float) -> None:
        """Request ``token`` (a move or a home) goes out; its reply is due in ``allow_s``."""
        self._write(f"m {token} {allow_s:.3f}")

    def disarm(self) -> None:
        self._write("d")

    def _write(self, line: str) -> None:
        try:
            self._send(line)
        except OSError:
            pass  # the keeper is gone: the server's watchdog is the net again

    def reports(self) -> list[tuple[int, float]]:
        """``(token, silence_ms)`` of every stop the keeper sent since the last call."""
        try:
            while chunk := os.read(self._out, 4096):
                self._pending += chunk
        except (BlockingIOError, OSError):
            pass
        *lines, self._pending = self._pending.split(b"\n")
        out = []
        for line in lines:
            kind, token, ms = (line.decode().split() + ["", "", ""])[:3]
            if kind == "stall":
                out.append((int(token), float(ms)))
        return out

    def close(self) -> None:
        self._shutdown()


def _end_keeper(proc: subprocess.Popen) -> None:
    """EOF on its stdin: the keeper closes its connection and exits."""
    proc.stdin.close()
    try:
        proc.wait(timeout=2.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    proc.stdout.close()


@dataclass
class LinkTiming:
    """The timing of one client's link, s (monotonic clock).

    max_gap_s / max_gap_where: the longest silence while commanded, and before which
    request. long_silences: ``(silence_s, request type)`` for every silence over
    :data:`LONG_SILENCE_S` while commanded. periods_s: between consecutive ``move``
    requests with no other request in between (the commanded period). stalls: one dict per
    guard stop (``silence_ms``, ``robot_t_s``).
    """

    max_gap_s: float = 0.0
    max_gap_where: str = ""
    long_silences: list[tuple[float, str]] = field(default_factory=list)
    periods_s: list[float] = field(default_factory=list)
    stalls: list[dict] = field(default_factory=list)
    _last_move_s: float | None = None

    def request(self, kind: str, now_s: float, armed_since_s: float | None,
                robot_t_s: float | None) -> float | None:
        """Note a request of ``kind`` at ``now_s``; ``armed_since_s``: the last reply's
        time if the robot is commanded. Returns the silence before it (None: not armed)."""
        if kind == "move" and self._last_move_s is not None and armed_since_s is not None:
            self.periods_s.append(now_s - self._last_move_s)
        self._last_move_s = now_s if kind == "move" else None
        if armed_since_s is None:
            return None
        gap_s = now_s - armed_since_s
        if gap_s > self.max_gap_s:
            self.max_gap_s, self.max_gap_where = gap_s, f"before {kind} at t={robot_t_s} s"
        if gap_s > LONG_SILENCE_S:
            self.long_silences.append((gap_s, kind))
        return gap_s

    def stall(self, silence_s: float, robot_t_s: float | None, measured: bool = False) -> None:
        """The guard stopped the robot after ``silence_s`` of silence while commanded;
        ``measured``: :meth:`request` counted that silence already (the thread's stop)."""
        self.stalls.append({"silence_ms": round(1000 * silence_s, 1), "robot_t_s": robot_t_s})
        self._last_move_s = None
        if measured:
            return
        if silence_s > self.max_gap_s:
            self.max_gap_s, self.max_gap_where = silence_s, f"before stop at t={robot_t_s} s"
        if silence_s > LONG_SILENCE_S:
            self.long_silences.append((silence_s, "stop"))

    def summary(self) -> dict:
        """JSON-able: longest silence, stalls, and the commanded period's median, 99th
        percentile and standard deviation (ms)."""
        p_ms = 1000 * np.asarray(self.periods_s)
        out = {"worst_gap_ms": round(1000 * self.max_gap_s, 1), "stalls": len(self.stalls),
               "moves": int(p_ms.size)}
        if p_ms.size:
            out.update(period_median_ms=round(float(np.median(p_ms)), 2),
                       period_p99_ms=round(float(np.percentile(p_ms, 99)), 2),
                       period_sd_ms=round(float(np.std(p_ms)), 2),
                       period_max_ms=round(float(p_ms.max()), 2))
        return out
