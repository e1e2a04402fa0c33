"""The link keeper: a small process beside the control loop that tells the robot to hold
when the loop is late (the client side of docs/hardware-protocol.md, section 5).

A ``RemotePlant`` starts it (``python madqn/hardware/keeper.py``, as a script: without the
package's imports it starts in a fraction of a second) once its own hello succeeded. The
keeper opens a second connection to the robot server with ``hello {role: "guard"}`` (same
token and TLS), which may only send ``stop``. The loop writes lines to its stdin:
``m TOKEN ALLOW_S`` before a ``move`` or ``home`` (its reply is due within ``ALLOW_S``),
``a TOKEN`` after a reply that commands the robot, ``d`` before any other request. When
``budget_s`` passes after an ``a``, or ``ALLOW_S + budget_s`` after an ``m``, with nothing
newer, the keeper sends ``stop`` (the robot holds; the loop's next ``move`` resumes), logs
it on stderr and writes ``stall TOKEN MS`` to its stdout, which the loop reads at its next
request. The ``m`` covers a loop stalled between a reply and its ``a``.

A process of its own, not a thread: a learner on a loaded machine can hold the
interpreter's lock for hundreds of ms (a compiled kernel, or a thread preempted while
holding it), and a thread needs that lock to send anything; this process needs only the
CPU, and asks for a higher scheduling priority where the system allows.
"""

from __future__ import annotations

import json
import os
import select
import socket
import sys
import time

if __package__:
    from madqn.hardware import protocol as P
    from madqn.hardware.security import client_context, open_link
else:  # run as a script: its directory is on sys.path, the package's __init__ is not run
    import protocol as P  # type: ignore[no-redef]
    from security import client_context, open_link  # type: ignore[no-redef]

PRIORITY_BOOST = 10  # nice steps the keeper asks for (Linux: needs CAP_SYS_NICE)


def boost_priority(boost: int = PRIORITY_BOOST) -> int | None:
    """Lower this process's nice value by ``boost``; the new value, or None if refused."""
    try:
        nice = max(os.getpriority(os.PRIO_PROCESS, 0) - boost, -20)
        os.setpriority(os.PRIO_PROCESS, 0, nice)
        return nice
    except (OSError, AttributeError):
        return None


def guard_connection(cfg: dict) -> socket.socket:
    """The guard's connection to the server of ``cfg`` (the client's link keywords);
    ConnectionError with the server's answer if it refuses a guard."""
    host, port = cfg["host"], int(cfg["port"])
    tls = cfg.get("tls_ca") is not None or cfg.get("tls_fingerprint") is not None
    sock = open_link(host, port, float(cfg["connect_timeout_s"]), float(cfg["read_timeout_s"]),
                     client_context(cfg.get("tls_ca"), cfg.get("tls_fingerprint")) if tls else None,
                     cfg.get("tls_ca"), cfg.get("tls_fingerprint"))
    reply = P.exchange(sock, P.hello_request(cfg.get("token"), "madqn-keeper", role="guard"))
    if reply.get("type") != "hello":
        sock.close()
        raise ConnectionError(f"the server refused a guard connection: {reply.get('code')}: "
                              f"{reply.get('message')}")
    return sock


def serve(sock: socket.socket, budget_s: float, commands: int, out) -> None:
    """Read ``a TOKEN`` / ``d`` lines from the fd ``commands`` until EOF; send ``stop``
    when an ``a`` is ``budget_s`` old."""
    deadline, token, armed_s, pending = None, "", 0.0, b""
    while True:
        wait = None if deadline is None else max(deadline - time.monotonic(), 0.0)
        ready, _, _ = select.select([commands], [], [], wait)
        if ready:
            data = os.read(commands, 4096)
            if not data:
                return  # the loop closed the link (or is gone)
            *lines, pending = (pending + data).split(b"\n")
            for line in lines:
                if line.startswith(b"a "):
                    token, armed_s = line[2:].decode(), time.monotonic()
                    deadline = armed_s + budget_s
                elif line.startswith(b"m "):
                    token, allow = line[2:].decode().split()
                    armed_s = time.monotonic() + float(allow)  # the reply's latest time
                    deadline = armed_s + budget_s
                elif line == b"d":
                    deadline = None
            continue
        deadline = None
        silence_ms = 1000 * (time.monotonic() - armed_s)
        P.exchange(sock, P.stop_request())
        print(f"madqn.hardware.keeper: the control loop was silent {silence_ms:.0f} ms: sent "
              "stop (the robot holds; the next move resumes)", file=sys.stderr, flush=True)
        out.write(f"stall {token} {silence_ms:.1f}\n")
        out.flush()


def main() -> None:
    cfg = json.loads(sys.stdin.readline())
    boost_priority()
    try:
        sock = guard_connection(cfg)
    except (OSError, EOFError, ValueError, P.FrameError) as exc:
        print(f"error {json.dumps(str(exc))}", flush=True)
        return
    print("ready", flush=True)
    try:
        serve(sock, float(cfg["budget_s"]), sys.stdin.fileno(), sys.stdout)
    except (OSError, EOFError, P.FrameError) as exc:
        print(f"madqn.hardware.keeper: the guard connection failed: {exc}", file=sys.stderr,
              flush=True)
    finally:
        sock.close()


if __name__ == "__main__":
    main()
