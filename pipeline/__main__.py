"""``python -m pipeline stage=<name> [overrides]``: run a stage of the paper's pipeline.

Stages: sim_train, hw_train, trajectory, payload, foam, collision, nitinol, shield_sweep,
figures, tables, all. Upstream stages are pulled from the cache, or computed if missing.
"""

import hydra
from omegaconf import DictConfig

from pipeline.config import register

register()


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    from pipeline.runner import run

    run(cfg)


if __name__ == "__main__":
    main()
