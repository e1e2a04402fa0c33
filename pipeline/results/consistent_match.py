"""The history match of the twin on KMOC's reported RMS (docs/readings.md item 21).

The inputs and their ranges come from ``conf/consistent/default.yaml``, the observations
from ``data/paper/observations.yaml`` alone. A design point ``(wave, index)`` is an
ordinary cached run of ``stage=consistent`` keyed by its values, which come from the
design of its wave, which comes from the cached results of the wave before
(:func:`history`). A member is the configuration with every input set from one point
not implausible, written as ``conf/member/<id>.yaml``.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from omegaconf import DictConfig, OmegaConf, open_dict

from madqn import history_match as hm
from pipeline.engine.cache import ROOT

MEMBERS_FILE = "members.csv"  # the members' inputs and stage keys, beside their csv files


def dynamic_family(cfg: DictConfig) -> bool:
    """Whether ``cfg`` matches the dynamic family (readings item 23, ``consistent=dynamic``:
    inputs of the twin in MuJoCo), which runs on ``plant=mujoco`` only."""
    dynamic = any(str(k).startswith("plant.dynamic.") for spec in cfg.consistent.inputs.values()
                  for k in spec["keys"])
    if dynamic != (cfg.plant.kind == "mujoco"):
        raise ValueError("the dynamic family's match runs on the dynamic twin: give both "
                         "plant=mujoco and consistent=dynamic, or neither "
                         f"(plant.kind={cfg.plant.kind}, consistent inputs "
                         f"{'with' if dynamic else 'without'} plant.dynamic)")
    return dynamic


def member_id(cfg: DictConfig, base: str, k: int) -> str:
    """Member ``k``'s id (``base`` the reading's letter, m or e): ``d`` before it on the
    dynamic family, so both families' override files live in conf/member/."""
    return f"{'d' if dynamic_family(cfg) else ''}{base}{k:02d}"


def inputs(cfg: DictConfig) -> list[hm.Input]:
    """The match's inputs, in the config's order."""
    dynamic_family(cfg)  # a family on the wrong plant fails before anything runs
    out = []
    for name, spec in cfg.consistent.inputs.items():
        out.append(hm.Input(str(name), float(spec.low), float(spec.high),
                            bool(spec.get("log", False)), str(spec.get("unit", "-"))))
    return out


def observations(cfg: DictConfig) -> dict[str, Any]:
    """The observations' ids, z (k,) and variances var_obs, var_disc (k,), mm and mm^2."""
    path = Path(cfg.consistent.observations)
    data = yaml.safe_load((path if path.is_absolute() else ROOT / path).read_text())
    obs = data["observations"]
    z = np.array([float(o["z_mm"]) for o in obs])
    return {"ids": [o["id"] for o in obs], "z": z, "entries": obs,
            "var_obs": (np.array([float(o["sd_obs_frac"]) for o in obs]) * z) ** 2,
            "var_disc": (np.array([float(o["sd_disc_frac"]) for o in obs]) * z) ** 2}


def settings(cfg: DictConfig, values: dict[str, float]) -> dict[str, Any]:
    """The config keys and values a point sets (``gravity`` inputs as a vector)."""
    out: dict[str, Any] = {}
    for name, spec in cfg.consistent.inputs.items():
        v = float(values[name])
        if spec.get("gravity", False):
            a = math.radians(v)
            v = [round(math.sin(a), 12), round(math.cos(a), 12), 0.0]
        for key in spec["keys"]:
            out[str(key)] = v
    for spec in cfg.consistent.inputs.values():  # a numerics rule (consistent=dynamic)
        rule = spec.get("fine_step")
        if rule and all(float(values[n]) < float(lim) for n, lim in rule["below"].items()):
            out.update({str(k): v for k, v in rule["set"].items()})
    return out


def apply(cfg: DictConfig, values: dict[str, float]) -> DictConfig:
    """A copy of ``cfg`` with every input set to ``values`` (by name)."""
    out = copy.deepcopy(cfg)
    with open_dict(out):
        for key, v in settings(cfg, values).items():
            OmegaConf.update(out, key, v, merge=False, force_add=True)
    return out


def point_cfg(cfg: DictConfig, wave: int, index: int) -> DictConfig:
    """``cfg`` with ``consistent.wave``/``index`` set (the point's stage run)."""
    out = copy.deepcopy(cfg)
    with open_dict(out):
        out.consistent.wave, out.consistent.index, out.consistent.member = wave, index, None
        # how the collecting run treats members is not part of a point: a pending collect
        # reads the points the waves computed under the same keys
        out.consistent.members_pending = False
    return out


# the point being keyed, by its config object: spares each point's key from re-deriving
# the waves before it (a copy and a dump of the whole config, per point)
_KNOWN: dict[int, tuple[DictConfig, int, int, dict[str, float]]] = {}


def _points(cfg: DictConfig, wave: int, unit: np.ndarray):
    """``(index, config)`` for each point of ``wave`` (``unit``: its design, n x d), one
    config reused and the point's values known, so that keying it copies nothing."""
    pcfg, ins = point_cfg(cfg, wave, 0), inputs(cfg)
    try:
        for i in range(len(unit)):
            with open_dict(pcfg):
                pcfg.consistent.index = i
            values = hm.to_values(ins, unit[i])[0]  # row by row, as point_values draws it
            _KNOWN[id(pcfg)] = (pcfg, wave, i, {inp.name: float(v) for inp, v in
                                                zip(ins, values, strict=True)})
            yield i, pcfg
    finally:
        _KNOWN.pop(id(pcfg), None)


def _collect_cfg(cfg: DictConfig) -> DictConfig:
    return point_cfg(cfg, None, None)


def history(cfg: DictConfig, until: int | None = None) -> list[hm.Wave]:
    """The waves through ``until`` (all, to the stop rule, by default), each point's runs
    read from the cache (computed, in a row, when missing)."""
    return list(_history(OmegaConf.to_yaml(_collect_cfg(cfg)), until))


@functools.lru_cache(maxsize=16)
def _history(cfg_yaml: str, until: int | None) -> tuple[hm.Wave, ...]:
    from pipeline.engine.cache import source_fingerprint

    cfg = OmegaConf.create(cfg_yaml)
    obs, c, code = observations(cfg), cfg.consistent, source_fingerprint()
    stored = stored_points(cfg)

    def run_wave(wave: int, unit: np.ndarray):
        per_obs = []
        for _, pcfg in _points(cfg, wave, unit):
            rms = _point_rms(pcfg, code, stored)
            per_obs.append([np.asarray(rms[o], float) for o in obs["ids"]])
        mean = np.array([[r.mean() for r in p] for p in per_obs])
        var = np.array([[r.var(ddof=1) for r in p] for p in per_obs])
        return mean, var

    return tuple(hm.waves(run_wave, len(inputs(cfg)), obs["z"], obs["var_obs"],
                          obs["var_disc"], int(c.points_per_wave), int(cfg.seeds),
                          seed=int(c.design_seed), max_waves=int(c.max_waves),
                          keep_stop=float(c.keep_stop), method=str(c.method), until=until))


def _point_rms(pcfg: DictConfig, code: str, stored: dict[str, dict]) -> dict[str, list]:
    """A design point's per-seed RMS: from the cache, else from the committed points of
    the same key (the same values, code and libraries), else computed."""
    from pipeline.engine.runner import Resolver

    resolver = Resolver(pcfg, code=code)
    key = resolver.key("consistent")
    if resolver.cache.lookup("consistent", key) is None and key in stored:
        return stored[key]["rms_mm"]
    return resolver.ensure("consistent").manifest["meta"]["rms_mm"]


def _points_path(cfg: DictConfig) -> Path:
    path = Path(cfg.consistent.points_out)
    return path if path.is_absolute() else ROOT / path


def stored_points(cfg: DictConfig) -> dict[str, dict]:
    """The committed design points (``consistent.points_out``, JSON lines) by cache key."""
    path = _points_path(cfg)
    if not path.exists():
        return {}
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {r["key"]: r for r in rows}


def write_points(cfg: DictConfig, waves: list[hm.Wave], path: Path) -> None:
    """Every design point of ``waves`` as a JSON line: wave, index, its cache key, its
    values and its per-seed RMS (mm) per observation (what :func:`stored_points` reads)."""
    from pipeline.engine.cache import source_fingerprint
    from pipeline.engine.runner import Resolver

    code, stored, lines = source_fingerprint(), stored_points(cfg), []
    for w in waves:
        for i, pcfg in _points(cfg, w.number, w.unit):
            key = Resolver(pcfg, code=code).key("consistent")
            lines.append(json.dumps({"wave": w.number, "index": i, "key": key,
                                     "values": point_values(pcfg, w.number, i),
                                     "rms_mm": _point_rms(pcfg, code, stored)},
                                    sort_keys=True))
    path.write_text("".join(f"{line}\n" for line in lines))


def keys_digest(keys: dict[str, str]) -> str:
    """A short digest of a member's claim-stage keys (what its committed values came from)."""
    return hashlib.sha256(json.dumps(keys, sort_keys=True).encode()).hexdigest()[:20]


def point_values(cfg: DictConfig, wave: int, index: int) -> dict[str, float]:
    """The values of design point ``index`` of ``wave`` (from the waves before it)."""
    hit = _KNOWN.get(id(cfg))
    if hit is not None and hit[0] is cfg and hit[1:3] == (wave, index):
        return hit[3]
    c, ins = cfg.consistent, inputs(cfg)
    if not 1 <= wave <= int(c.max_waves) or not 0 <= index < int(c.points_per_wave):
        raise ValueError(f"no design point {index} of wave {wave}: waves 1-{c.max_waves}, "
                         f"points 0-{int(c.points_per_wave) - 1}")
    unit = _design(cfg, wave)
    if unit is None:
        raise ValueError(f"the match stopped before wave {wave}: "
                         f"{history(cfg, wave - 1)[-1].stop}")
    return {inp.name: float(v) for inp, v in
            zip(ins, hm.to_values(ins, unit[index])[0], strict=True)}


def _design(cfg: DictConfig, wave: int) -> np.ndarray | None:
    """Wave ``wave``'s design in unit coordinates (points x inputs), drawn in the region
    the waves before it left; None when the match stopped before it."""
    c, n_inputs = cfg.consistent, len(inputs(cfg))
    box = hm.next_box(history(cfg, wave - 1), n_inputs)
    if box is None:
        return None
    return hm.design(int(c.points_per_wave), n_inputs, int(c.design_seed) + wave, box,
                     str(c.method))


def wave_points(cfg: DictConfig, wave: int) -> list[int] | None:
    """The point indices of ``wave`` to run (None once the match has stopped before it);
    points committed with the same key (``consistent.points_out``) are not run again."""
    if wave > int(cfg.consistent.max_waves):
        return None
    unit = _design(cfg, wave)
    if unit is None:
        return None
    from pipeline.engine.cache import source_fingerprint
    from pipeline.engine.runner import Resolver

    code, stored = source_fingerprint(), stored_points(cfg)
    return [i for i, pcfg in _points(cfg, wave, unit)
            if Resolver(pcfg, code=code).key("consistent") not in stored]


def members(cfg: DictConfig) -> list[dict[str, Any]]:
    """The members: ``consistent.members`` points spread by maximin over the points not
    implausible of every wave; each ``{id, wave, index, values, unit}``."""
    waves = history(cfg)
    ins = inputs(cfg)
    rows = [(w.number, i, w.unit[i]) for w in waves for i in np.flatnonzero(w.keep)]
    if not rows:
        return []
    unit = np.array([r[2] for r in rows])
    chosen = hm.maximin(unit, int(cfg.consistent.members))
    out = []
    for k, j in enumerate(chosen, start=1):
        wave, index, u = rows[j]
        values = hm.to_values(ins, u)[0]
        out.append({"id": member_id(cfg, "m", k), "wave": int(wave), "index": int(index), "unit": u,
                    "values": {inp.name: float(v) for inp, v in zip(ins, values, strict=True)}})
    return out


def member_yaml(cfg: DictConfig, member: dict[str, Any],
                of: str = "the consistent twins,", make: str = "make consistent; "
                "docs/readings.md item 21") -> str:
    """The member's Hydra override file: ``+member=<id>`` sets every input (``of`` and
    ``make``: the reading, for its header)."""
    tree = OmegaConf.create({"consistent": {"member": member["id"]}})
    for key, v in settings(cfg, member["values"]).items():
        OmegaConf.update(tree, key, v, force_add=True)
    family = "plant=mujoco consistent=dynamic " if dynamic_family(cfg) else ""
    head = (f"# @package _global_\n# Member {member['id']} of {of} design point "
            f"{member['index']} of wave {member['wave']} ({make}).\n# Written by the match: "
            f"any stage runs on it with {family}+member={member['id']}.\n")
    return head + OmegaConf.to_yaml(tree)


def member_cfg(cfg: DictConfig, member: dict[str, Any]) -> DictConfig:
    """``cfg`` as ``+member=<id>`` composes it (the file's tree merged last)."""
    tree = OmegaConf.create(yaml.safe_load(member_yaml(cfg, member)))
    out = _collect_cfg(cfg)
    with open_dict(out):
        return OmegaConf.merge(out, tree)


def write_members(cfg: DictConfig) -> list[str]:
    """Write every member's override file to ``consistent.member_conf`` (stale ones
    removed); their ids."""
    folder = Path(cfg.consistent.member_conf)
    folder.mkdir(parents=True, exist_ok=True)
    chosen = members(cfg)
    for old in folder.glob(f"{member_id(cfg, 'm', 0)[:-2]}[0-9]*.yaml"):
        old.unlink()
    for m in chosen:
        (folder / f"{m['id']}.yaml").write_text(member_yaml(cfg, m))
    return [m["id"] for m in chosen]


def member_keys(cfg: DictConfig) -> dict[str, str]:
    """The keys of a member's claim stages (nothing is computed); the same as
    ``pipeline.stages.consistent.member_keys``, here so that results import no stage."""
    from pipeline.engine.runner import Resolver
    from pipeline.results.robustness_map import CLAIM_STAGES

    resolver = Resolver(cfg)
    return {s: resolver.key(s) for s in CLAIM_STAGES}


def committed_members(members_dir: Path) -> dict[str, tuple[str, Path]]:
    """The members whose per-seed values are committed under ``members_dir`` (root-relative
    unless absolute): id -> (its stage-keys digest, its per-seed csv)."""
    folder = members_dir if members_dir.is_absolute() else ROOT / members_dir
    index = folder / MEMBERS_FILE
    if not index.exists():
        return {}
    table = pd.read_csv(index, dtype={"stage_keys": str}, keep_default_na=False)
    if "stage_keys" not in table:
        return {}
    return {str(r.id): (str(r.stage_keys), folder / f"{r.id}.csv")
            for r in table.itertuples() if r.stage_keys and (folder / f"{r.id}.csv").exists()}


def members_to_run(cfg: DictConfig) -> list[str]:
    """The ids of the members whose per-seed values are not committed with the keys their
    claim stages have now."""
    committed = committed_members(Path(cfg.consistent.members_out))
    return [m["id"] for m in members(cfg) if committed.get(m["id"], ("",))[0]
            != keys_digest(member_keys(member_cfg(cfg, m)))]


def progress(cfg: DictConfig, wave: int, points: list[int] | None) -> str:
    """One line on the match before ``wave``: what the wave before kept, what runs next."""
    done = history(cfg, wave - 1)
    before = (f"; wave {done[-1].number} kept {int(done[-1].keep.sum())} of "
              f"{len(done[-1].keep)}" if done else "")
    if points is None:
        return f"consistent: the match stopped after wave {wave - 1}" + (
            f" ({done[-1].stop})" if done and done[-1].stop else "") + before
    box = hm.next_box(done, len(inputs(cfg)))
    n = int(cfg.consistent.points_per_wave)
    return (f"consistent: wave {wave}: {len(points)} of its {n} points to run "
            f"({n - len(points)} committed), in a box of {hm.box_volume(box):.3g} of the "
            f"prior{before}")


def main(argv: list[str]) -> str:
    """``python -m pipeline.results.consistent_match wave <w> [overrides]`` prints the
    point indices of wave w to run comma-separated ('' when all are committed, ``stop``
    once the match has stopped); ``members [overrides]``
    writes conf/member/<id>.yaml and prints the ids."""
    from hydra import compose, initialize_config_dir

    from pipeline.engine.config import register

    what, rest = argv[0], argv[1:]
    wave = int(rest.pop(0)) if what == "wave" else None
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", overrides=rest)
    if what == "wave":
        points = wave_points(cfg, wave)
        print(progress(cfg, wave, points), file=sys.stderr)
        return "stop" if points is None else ",".join(str(i) for i in points)
    if what == "members":
        ids, run = write_members(cfg), members_to_run(cfg)
        print(f"consistent: {len(ids)} members ({', '.join(ids) or 'none'}) written to "
              f"{cfg.consistent.member_conf}/, {len(run)} to run", file=sys.stderr)
        return ",".join(run)
    raise ValueError(f"unknown command {what!r}; valid: wave, members")


if __name__ == "__main__":
    if not sys.argv[1:] or {"-h", "--help"} & set(sys.argv[1:]):
        print("usage: python -m pipeline.results.consistent_match wave W [HYDRA_OVERRIDE ...]\n"
              "       python -m pipeline.results.consistent_match members [HYDRA_OVERRIDE ...]\n\n"
              "Print wave W's design point indices to run for consistent.index=... (empty when\n"
              "all are committed, 'stop' once the match has stopped), or write\n"
              "conf/member/<id>.yaml and print the ids of the members to run\n"
              "(make consistent uses both; docs/pipeline.md, \"The consistent twins\").")
        raise SystemExit(0)
    try:
        print(main(sys.argv[1:]))
    except Exception as exc:  # a bad override or a missing wave: the message alone
        raise SystemExit(f"error: {exc}") from None
