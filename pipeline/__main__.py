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
(:mod:`pipeline.results.diff`). ``python -m pipeline --help``: :data:`USAGE`, one screen
(the configuration: ``python -m pipeline --cfg job [overrides]``, Hydra's own).

The overrides are composed and checked (:func:`pipeline.engine.checked.compose_checked`)
before Hydra runs the stage, each value of a multirun's sweeps once, so that Hydra's
own errors (a wrong type, an unknown key) are one line with exit 2 too.
"""

import sys

import hydra
from omegaconf import DictConfig

from pipeline.engine.config import register

register()
EXIT_INVALID = 2
EXIT_LINK = 3
EXIT_FIT = 4
USAGE = """\
usage: python -m pipeline [stage=<name>] [key=value ...]   run a stage and what it needs
       python -m pipeline -m key=a,b [...]                  a Hydra multirun (a sweep)
       python -m pipeline why stage=<name> [overrides] [--all]  hit or miss, and why
       python -m pipeline diff [OLD] [NEW]                  what moved between two runs
       python -m pipeline cache export stage=<name> [overrides] --out FILE | --all
       python -m pipeline cache import FILE                 share computed stages

stages: {stages}

common overrides (the defaults shown):
  seeds={seeds} seed={seed}          the seeds a stage runs (seed .. seed + seeds - 1)
  profile=smoke           tiny sizes, numbers meaningless (writes figures/runs/)
  shield=paper|off|own_axis|uniform   shield.K_mm={K_mm:g} shield.beta={beta:g}
  agent=madqn|dqn|kmoc    hw_train.episodes={episodes}   cache.force=true (recompute)
  plant=twin|cc|remote plant.host=<robot>   robot=nylon|nitinol   effects=hardware|none
  source=sim|recorded     jobs={jobs} threads={threads}   +member=<id> (a consistent twin)

Every value is checked first: a bad one is refused in one line, exit 2.
The whole configuration: python -m pipeline --cfg job [overrides] (Hydra's --hydra-help).
Docs: README.md ("Using it"), docs/pipeline.md (configuration and overrides, cache, sweeps).
"""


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


def _usage() -> str:
    """:data:`USAGE` with the stage names and the composed defaults filled in."""
    import textwrap

    from pipeline.engine.checked import compose_checked
    from pipeline.engine.registry import STAGE_NAMES

    cfg = compose_checked([])
    stages = textwrap.fill(", ".join(STAGE_NAMES), 88, subsequent_indent="        ")
    return USAGE.format(stages=stages, seeds=cfg.seeds, seed=cfg.seed, jobs=cfg.jobs,
                        threads=cfg.threads, K_mm=cfg.shield.K_mm, beta=cfg.shield.beta,
                        episodes=cfg.hw_train.episodes)


def _precheck(args: list[str]) -> None:
    """Refuse, in one line with exit 2, what the run would refuse, before Hydra composes
    (Hydra's own errors are several lines and exit 1). Hydra's flags other than ``-m``
    (``--cfg``, ``--info``, ``-cp`` ...) are left to Hydra."""
    from madqn.validate import InvalidValue
    from pipeline.engine.checked import compose_checked, sweep_points

    multirun = bool({"-m", "--multirun"} & set(args))
    overrides = [a for a in args if a not in ("-m", "--multirun")]
    if any(a.startswith("-") for a in overrides):
        return
    try:
        for point in (sweep_points(overrides) if multirun else [overrides]):
            compose_checked(point)
    except InvalidValue as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(EXIT_INVALID)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help"):
        print(_usage(), end="")
        sys.exit(0)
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
    _precheck(sys.argv[1:])
    main()
