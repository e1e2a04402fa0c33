"""Round-trip time of the hardware link on loopback, and its share of a 20 Hz control period.

Starts ``python -m madqn.hardware.server`` (cc by default) on a free loopback port, then
times ``--steps`` move + read round trips twice: raw protocol frames on a socket, and
``RemotePlant.step`` (guard + round trip + Observation). One online learning step of the
MADQN controller (2 stacked learners 2-180-180-180-4, batch 100, Adam) is timed too, and
the share of the 50 ms period that link plus learning take is printed.

    .venv/bin/python benchmarks/link_latency.py [--plant twin] [--steps 2000] [--tls]

``--tls`` also serves over TLS (a self-signed pair from openssl in a temp folder) and
prints the TLS / plain ratios of p50 and p99, both measured in this one run.
"""

from __future__ import annotations

import argparse
import socket
import ssl
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from madqn.agents import make_controller
from madqn.hardware import protocol as P
from madqn.hardware.client import RemotePlant

PERIOD_S = 0.05  # 20 Hz control (paper, Fig. 7)


def start_server(plant: str, *tls_args: str) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "madqn.hardware.server", "--plant", plant,
                             "--port", "0", "--log-level", "ERROR", *tls_args],
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    if not line.startswith("listening on "):
        proc.kill()
        raise SystemExit(f"server did not start: {line!r}")
    return proc, int(line.rsplit(":", 1)[1])


def raw_round_trips_s(port: int, steps: int, ca: str | None = None) -> np.ndarray:
    """Seconds per move + read reply over a bare socket (TLS if ``ca``), shape (steps,)."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    if ca is not None:
        sock = ssl.create_default_context(cafile=ca).wrap_socket(sock,
                                                                 server_hostname="127.0.0.1")

    def ask(msg: dict) -> dict:
        return P.exchange(sock, msg)

    ask(P.hello_request())
    ask(P.home_request(reset=True, seed=0))
    out = np.empty(steps)
    for k in range(steps):
        dq = [0.1, -0.1] if (k // 20) % 2 == 0 else [-0.1, 0.1]  # stay near straight
        t0 = time.perf_counter()
        reply = ask(P.move_request(dq))
        out[k] = time.perf_counter() - t0
        if reply["type"] != "read":
            raise RuntimeError(f"unexpected reply {reply}")
    sock.close()
    return out


def remote_steps_s(port: int, steps: int, ca: str | None = None) -> np.ndarray:
    """Seconds per ``RemotePlant.step`` (TLS if ``ca``), shape (steps,)."""
    plant = RemotePlant(port=port, tls_ca=ca)
    plant.reset(0)
    out = np.empty(steps)
    for k in range(steps):
        dq = [0.1, -0.1] if (k // 20) % 2 == 0 else [-0.1, 0.1]
        t0 = time.perf_counter()
        plant.step(dq)
        out[k] = time.perf_counter() - t0
    plant.close()
    return out


def interleaved(measure, links: list[tuple[int, str | None]], steps: int, block: int = 200
                ) -> list[np.ndarray]:
    """``measure(port, block, ca)`` over each link in turn, block by block: (steps,) each."""
    out: list[list[np.ndarray]] = [[] for _ in links]
    for _ in range(max(1, steps // block)):
        for i, (port, ca) in enumerate(links):
            out[i].append(measure(port, min(block, steps), ca))
    return [np.concatenate(o) for o in out]


def learning_steps_s(n: int) -> np.ndarray:
    """Seconds per online learning step of MADQN (two stacked learners), shape (n,)."""
    ctrl = make_controller("madqn", seed=0)
    rng = np.random.default_rng(0)
    active = np.ones(1, dtype=bool)
    for _ in range(ctrl.cfg.batch_size + ctrl.cfg.learning_starts):
        delta, nxt = rng.normal(0, 5, (1, 2)), rng.normal(0, 5, (1, 2))
        ctrl.observe(delta, rng.integers(0, 4, (1, 2)), rng.normal(size=(1, 2)), nxt,
                     np.zeros(1, dtype=bool), active)
    ctrl.learn(active)  # first call allocates
    out = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        ctrl.learn(active)
        out[k] = time.perf_counter() - t0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", default="cc", help="served plant: cc, twin or nitinol")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--learn-steps", type=int, default=200)
    ap.add_argument("--tls", action="store_true", help="also over TLS; print the ratios")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        servers = [start_server(args.plant)]
        ca = None
        if args.tls:
            ca, key = str(Path(tmp, "robot.crt")), str(Path(tmp, "robot.key"))
            subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                            "ec_paramgen_curve:P-256", "-nodes", "-days", "1", "-subj",
                            "/CN=bench", "-addext", "subjectAltName=IP:127.0.0.1", "-keyout",
                            key, "-out", ca], check=True, capture_output=True)
            servers.append(start_server(args.plant, "--tls-cert", ca, "--tls-key", key))
        links = [(servers[0][1], None)] + ([(servers[1][1], ca)] if args.tls else [])
        try:  # plain and TLS in alternating blocks, so both see the same machine load
            raw = interleaved(raw_round_trips_s, links, args.steps)
            remote = interleaved(remote_steps_s, links, args.steps)
        finally:
            for proc, _ in servers:
                proc.terminate()
                proc.wait(5)
    rows = [("link: move + read frames", raw[0]), ("RemotePlant.step", remote[0])]
    if args.tls:
        rows += [("TLS link: move + read frames", raw[1]), ("TLS RemotePlant.step", remote[1])]
    raw, remote = raw[0], remote[0]
    learn = learning_steps_s(args.learn_steps)
    rows.append(("MADQN learning step", learn))
    print(f"served plant: {args.plant}; {args.steps} steps; loopback, TCP_NODELAY")
    print(f"{'what':<34}{'p50 ms':>10}{'p99 ms':>10}{'max ms':>10}")
    for name, t in rows:
        p50, p99 = np.percentile(t, [50, 99]) * 1e3
        print(f"{name:<34}{p50:>10.3f}{p99:>10.3f}{t.max() * 1e3:>10.3f}")
    for q in (50, 99):
        share = (np.percentile(remote, q) + np.percentile(learn, q)) / PERIOD_S
        print(f"share of the 50 ms period (step + learning, p{q}): {100 * share:.1f} %")
    print(f"goal p99 link < 2 ms: {'met' if np.percentile(raw, 99) < 2e-3 else 'NOT met'}")
    if args.tls:
        for (name, plain), (_, tls) in zip(rows[:2], rows[2:4], strict=True):
            r50, r99 = np.percentile(tls, [50, 99]) / np.percentile(plain, [50, 99])
            print(f"TLS / plain, {name}: p50 x{r50:.2f}, p99 x{r99:.2f}")


if __name__ == "__main__":
    main()
