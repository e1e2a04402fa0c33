"""The robot server: ``python -m madqn.hardware.server`` (options below and in
docs/hardware.md), and the names a lab's own server needs (:class:`RobotServer`,
:class:`Robot`, :class:`Reading`, ...), re-exported from :mod:`.serving` and :mod:`.driver`.

The serving logic lives in :mod:`madqn.hardware.serving`; this module is its command line.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import ssl
import sys
import threading

from madqn.hardware import protocol as P
from madqn.hardware.driver import (
    MAX_STEP_MM,
    SERVABLE,
    PlantRobot,
    Reading,
    Robot,
    clamp_to_disk,
    file_sha256,
    parse_params,
    reading_message,
    serve_plant,
)
from madqn.hardware.security import InsecureBind, is_loopback, server_context
from madqn.hardware.serving import WATCHDOG_S, RobotServer

__all__ = ["MAX_STEP_MM", "WATCHDOG_S", "InsecureBind", "PlantRobot", "Reading", "Robot",
           "RobotServer", "clamp_to_disk", "file_sha256", "is_loopback", "main",
           "reading_message"]

log = logging.getLogger("madqn.hardware.server")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m madqn.hardware.server",
                                 description="Serve a plant as a robot over the hardware link.")
    ap.add_argument("--plant", default="twin", choices=SERVABLE)
    ap.add_argument("--host", default="127.0.0.1", help="off loopback: --token and TLS needed")
    ap.add_argument("--port", type=int, default=P.DEFAULT_PORT, help="0 picks a free port")
    ap.add_argument("--token", default=os.environ.get("MADQN_ROBOT_TOKEN"),
                    help="shared secret clients must send at hello (env MADQN_ROBOT_TOKEN)")
    ap.add_argument("--tls-cert", help="PEM certificate: serve over TLS (make cert)")
    ap.add_argument("--tls-key", help="PEM private key of --tls-cert")
    ap.add_argument("--insecure", action="store_true",
                    help="allow a non-loopback bind without token or TLS (logged, and stated "
                         "in every hello reply)")
    ap.add_argument("--watchdog-ms", type=float, default=1000 * WATCHDOG_S)
    ap.add_argument("--max-step-mm", type=float, default=MAX_STEP_MM)
    ap.add_argument("--serial", help="the robot's serial or name (in every hello reply: a "
                    "client keys its results by it)")
    ap.add_argument("--log-level", default="INFO")
    ap.add_argument("--set", nargs="+", action="extend", default=[], metavar="NAME=VALUE",
                    help="plant constructor argument; VALUE is JSON or YAML (0.9, [1, 2], "
                         "true, a word)")
    ap.add_argument("params", nargs="*", metavar="NAME=VALUE", help="same as --set")
    args = ap.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    if (args.tls_cert is None) != (args.tls_key is None):
        ap.exit(2, "error: --tls-cert and --tls-key go together\n")
    try:
        robot = serve_plant(args.plant, parse_params([*args.params, *args.set]),
                            args.max_step_mm, args.serial)
        tls = None if args.tls_cert is None else server_context(args.tls_cert, args.tls_key)
        server = RobotServer(robot, args.host, args.port, args.token, args.watchdog_ms / 1000,
                             tls=tls, insecure=args.insecure)
    except (ValueError, OSError, ssl.SSLError) as exc:  # InsecureBind is a ValueError
        ap.exit(2, f"error: {exc}\n")
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    server.start()
    host, port = server.address
    log.info("serving %s over %s", robot.name, "TLS" if tls else "plain TCP")
    print(f"listening on {host}:{port}", flush=True)
    done.wait()
    server.close()


if __name__ == "__main__":
    main()
