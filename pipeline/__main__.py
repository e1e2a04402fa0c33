"""``python -m pipeline stage=<name> [overrides]``: run a stage of the paper's pipeline.

Stages: sim_train, hw_train, trajectory, payload, foam, collision, nitinol, shield_sweep,
jacobian, figures, tables, report, all (and robustness, calibrate). Upstream stages are
pulled from the cache, or computed if missing. Every value is checked first
(:mod:`pipeline.engine.validate`): a bad one is refused with one line on stderr naming
the key and the rule, exit status 2, before anything is computed.
With ``plant=remote``, a robot server that cannot be reached or refuses the link is
reported in two lines, the error and what to check, exit status 3 (in a multirun the launcher
reports it, traceback and all). A calibration whose log cannot identify a parameter is
reported the same way (the parameter, then the likely cause and where the log is), exit 4.

``python -m pipeline cache export stage=<name> [overrides] --out FILE`` (or ``--all``) and
``python -m pipeline cache import FILE``: share computed stages as one archive
(:mod:`pipeline.engine.share`, :mod:`pipeline.engine.share_cli`). ``python -m pipeline why
stage=<name> [overrides]``: hit or miss for the stage and its upstream, and why
(:mod:`pipeline.engine.why_cli`).
``python -m pipeline diff [OLD] [NEW]``: what moved between two runs' results
(:mod:`pipeline.results.diff`).
"""

import sys

import hydra
from omegaconf import DictConfig

from pipeline.engine.config import register

register()
EXIT_INVALID = 2
EXIT_LINK = 3
EXIT_FIT = 4


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from madqn.validate import InvalidValue
    from pipeline.engine.validate import validate

    try:
        validate(cfg, HydraConfig.get().runtime.choices)
    except InvalidValue as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(EXIT_INVALID)
    from pipeline.engine.progress import quiet_libraries
    from pipeline.engine.runner import run

    quiet_libraries()  # after Hydra set up logging: the pipeline's lines only
    from madqn.calibration import FitError
    from madqn.hardware.client import RemoteError

    try:
        run(cfg)
    except FitError as exc:  # the log cannot identify a parameter: what and why
        print(f"error: calibration: {exc}\n  {exc.advice}", file=sys.stderr)
        sys.exit(EXIT_FIT)
    except (ConnectionError, RemoteError) as exc:
        # a sweep's launcher reports a failed job with its traceback (SLURM: the job's log)
        if cfg.plant.kind != "remote" or HydraConfig.get().mode == RunMode.MULTIRUN:
            raise
        p = cfg.plant
        print(f"error: the robot link to {p.host}:{p.port}: {exc}\n  {_link_hint(exc, p.port)}",
              file=sys.stderr)
        sys.exit(EXIT_LINK)


def _link_hint(exc: Exception, port: int) -> str:
    """What to check for a link that failed with ``exc``."""
    code = getattr(exc, "code", None)
    if code is None:  # nothing answered, or the TLS handshake failed
        return (f"is a robot server listening there? (python -m madqn.hardware.server "
                f"--plant twin --port {port}; docs/hardware.md)")
    if code in ("unauthorized", "rate_limited"):
        return "plant.token must be the server's --token (docs/hardware.md)"
    return "the server's error codes are in docs/hardware-protocol.md"


def _subcommand(name: str):
    """The ``cli(argv) -> int`` of a subcommand (read before Hydra, which would take its
    arguments for overrides), or None."""
    if name == "cache":
        from pipeline.engine.share_cli import cli
    elif name == "why":
        from pipeline.engine.why_cli import cli
    elif name == "diff":
        from pipeline.results.diff import main as cli
    else:
        return None
    return cli


if __name__ == "__main__":
    sub = _subcommand(sys.argv[1]) if len(sys.argv) > 1 else None
    if sub is not None:
        from madqn.hardware.errors import RemoteError

        try:
            sys.exit(sub(sys.argv[2:]))
        except (ConnectionError, RemoteError) as exc:  # a remote stage's key asks the robot
            port = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("plant.port=")),
                        "5555")
            print(f"error: the robot link: {exc}\n  {_link_hint(exc, port)}", file=sys.stderr)
            sys.exit(EXIT_LINK)
    main()
