"""MCAP recording of control runs, and reading them back (the only module that touches files).

One file per run, zstd-compressed chunks, JSON messages (orjson, so floats round-trip
bit-exactly; non-finite floats are written as ``null`` and read back as NaN):

* ``/step``: one flat row per control step (:data:`STEP_FIELDS` plus extra scalar keys),
  with a registered JSON schema.
* ``/episode``: one summary row per episode (:data:`EPISODE_FIELDS` plus extras).
* ``/tf`` (``foxglove.FrameTransform``) and ``/scene`` (``foxglove.SceneUpdate``): the
  backbone, tip, target, foam and rod for Foxglove's 3D panel, every ``viz_every`` steps,
  in metres as Foxglove expects.

Log time is the plant clock ``t_s`` plus an offset that grows whenever the clock runs
backwards (a new seed or a plant reset), so every channel is in non-decreasing time order.
Metadata records: ``config`` (resolved config, JSON), ``run`` (source, cache key and free
keys, values JSON-encoded), ``versions``, ``scene`` (JSON) and, where stacked conditions
interleave their rows, ``order`` (the conditions in the order of the run's summary).
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import pandas as pd
from mcap.records import Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from madqn import foxglove_json as fx
from madqn.plant import Observation

SOURCES = ("cc", "twin", "mujoco", "nitinol", "remote")
STEP_FIELDS: dict[str, str] = {
    "seed": "integer", "episode": "integer", "step": "integer", "t_s": "number",
    "phase": "string",
    **{k: "number" for k in (
        "target_x_mm", "target_y_mm", "tip_x_mm", "tip_y_mm", "tip_z_mm", "true_tip_x_mm",
        "true_tip_y_mm", "error_mm", "delta_x_mm", "delta_y_mm", "chosen_pitch_mm",
        "chosen_yaw_mm", "action_pitch_mm", "action_yaw_mm", "boundary_pitch_mm",
        "boundary_yaw_mm", "reward_pitch", "reward_yaw", "q_pitch_mm", "q_yaw_mm",
        "contact_N", "payload_g", "epsilon")},
}
EPISODE_FIELDS: dict[str, str] = {
    "seed": "integer", "episode": "integer", "steps": "integer", "final_error_mm": "number",
    "mean_error_mm": "number", "reward_pitch": "number", "reward_yaw": "number",
    "terminated": "boolean", "wall_s": "number", "sim_s": "number",
}
STEP_REQUIRED = ("seed", "episode", "step", "t_s")
EPISODE_REQUIRED = ("seed", "episode")
_RUN_GAP_S = 1.0  # gap in log time between runs whose plant clocks restart
_JSON_OPTS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_SORT_KEYS


class McapReadError(ValueError):
    """A recorded file is truncated or corrupt; the message names the file."""


def row_schema(title: str, fields: Mapping[str, str], required: tuple[str, ...]) -> dict:
    """JSON schema (draft 2020-12) of a flat row: known fields typed, extras scalar."""
    def typed(t: str) -> dict:
        # null stands for NaN / inf, which JSON cannot carry
        return {"type": [t, "null"] if t == "number" else t}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": {k: typed(t) for k, t in fields.items()},
        "required": list(required),
        "additionalProperties": {"type": ["number", "integer", "string", "boolean", "null"]},
    }


_PLAIN = (float, int, str, bool, type(None))


def _scalar(key: str, value: Any) -> bool | int | float | str | None:
    """A JSON-safe Python scalar for a row value, or ValueError naming the field."""
    kind = type(value)
    if kind in _PLAIN:  # most values of a step row: no conversion
        return value
    if kind is np.float64:
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value)
    raise ValueError(f"row field {key!r} must be a scalar or a string, got {type(value).__name__}")


def _clean_row(row: Mapping[str, Any], required: tuple[str, ...], channel: str) -> dict:
    missing = [k for k in required if k not in row]
    if missing:
        raise ValueError(f"{channel} row is missing required fields: {', '.join(missing)}")
    return {str(k): _scalar(str(k), v) for k, v in row.items()}


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def library_versions() -> dict[str, str]:
    """Versions of the libraries that shape a run (read without importing them)."""
    dists = ("madqn", "numpy", "torch", "mcap", "orjson", "pandas", "foxglove-sdk")
    return {"python": platform.python_version(), **{d: _version(d) for d in dists}}


class McapRecorder:
    """Record a run to ``path``; a context manager and a ``Recorder`` for the control loop.

    ``metadata`` holds ``config`` (the resolved config, a JSON-able dict), ``cache_key``
    and any free keys (``stage``, ``condition``, ...); ``source`` is the plant behind the
    data (one of :data:`SOURCES`); ``scene`` describes the foam and rod for ``/scene``;
    ``/tf`` and ``/scene`` are written on steps divisible by ``viz_every`` (0: never).
    ``chunk_size`` bytes per zstd chunk bounds what a crash can lose.
    """

    def __init__(self, path: str | os.PathLike, metadata: Mapping[str, Any], source: str,
                 scene: Mapping[str, Any] | None = None, viz_every: int = 5,
                 chunk_size: int = 256 * 1024):
        if source not in SOURCES:
            raise ValueError(f"unknown source {source!r}; valid names: {', '.join(SOURCES)}")
        if viz_every < 0:
            raise ValueError(f"viz_every must be >= 0, got {viz_every}")
        self.path = Path(path)
        self.viz_every = int(viz_every)
        self.scene = dict(scene or {})
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"madqn {_version('madqn')}")
        self._channels = {
            "/step": self._json_channel("/step", "madqn.Step",
                                        row_schema("madqn.Step", STEP_FIELDS, STEP_REQUIRED)),
            "/episode": self._json_channel(
                "/episode", "madqn.Episode",
                row_schema("madqn.Episode", EPISODE_FIELDS, EPISODE_REQUIRED)),
            "/tf": self._json_channel("/tf", "foxglove.FrameTransform", fx.FRAME_TRANSFORM),
            "/scene": self._json_channel("/scene", "foxglove.SceneUpdate", fx.SCENE_UPDATE),
        }
        self._write_metadata(dict(metadata), source)
        self._offset_s = 0.0
        self._last_ns = 0
        # (condition, seed, episode)s whose foam is drawn: seeds and stacked conditions
        # interleave step by step, so a last-key check would redraw the mesh every frame
        self._static_for: set[tuple] = set()
        self._closed = False

    # -- setup ------------------------------------------------------------------------
    def _json_channel(self, topic: str, name: str, schema: dict) -> int:
        schema_id = self._writer.register_schema(name=name, encoding="jsonschema",
                                                 data=orjson.dumps(schema))
        return self._writer.register_channel(topic=topic, message_encoding="json",
                                             schema_id=schema_id)

    def _write_metadata(self, metadata: dict, source: str) -> None:
        config = metadata.pop("config", {})
        cache_key = str(metadata.pop("cache_key", ""))
        try:
            free = {str(k): orjson.dumps(v, option=_JSON_OPTS).decode()
                    for k, v in metadata.items()}
            config_json = orjson.dumps(config, option=_JSON_OPTS).decode()
            scene_json = orjson.dumps(self.scene, option=_JSON_OPTS).decode()
        except TypeError as exc:
            raise ValueError(f"metadata and scene must be JSON-serialisable: {exc}") from exc
        self._writer.add_metadata("config", {"json": config_json})
        self._writer.add_metadata("run", {"source": source, "cache_key": cache_key, **free})
        self._writer.add_metadata("versions", library_versions())
        self._writer.add_metadata("scene", {"json": scene_json})

    # -- the Recorder protocol --------------------------------------------------------
    def on_step(self, row: Mapping[str, Any], obs: Observation | None = None) -> None:
        """Write one ``/step`` row (and ``/tf`` + ``/scene`` every ``viz_every`` steps)."""
        clean = _clean_row(row, STEP_REQUIRED, "/step")
        t_s = float(clean["t_s"])
        if not np.isfinite(t_s):
            raise ValueError(f"/step row t_s must be finite, got {t_s}")
        if self._offset_s + t_s < self._last_ns * 1e-9 - 1e-9:  # the plant clock restarted
            self._offset_s = self._last_ns * 1e-9 + _RUN_GAP_S - t_s
        log_ns = max(self._last_ns, int(round((self._offset_s + t_s) * 1e9)))
        self._add("/step", log_ns, clean)
        if self.viz_every and clean["step"] % self.viz_every == 0:
            self._visualise(log_ns, clean, obs)

    def on_episode(self, row: Mapping[str, Any]) -> None:
        """Write one ``/episode`` summary at the time of the latest step."""
        self._add("/episode", self._last_ns, _clean_row(row, EPISODE_REQUIRED, "/episode"))

    # -- writing ----------------------------------------------------------------------
    def _add(self, topic: str, log_ns: int, message: dict) -> None:
        if self._closed:
            raise RuntimeError(f"recorder for {self.path} is closed")
        self._writer.add_message(self._channels[topic], log_time=log_ns,
                                 data=orjson.dumps(message, option=orjson.OPT_SERIALIZE_NUMPY),
                                 publish_time=log_ns)
        self._last_ns = log_ns

    def _visualise(self, log_ns: int, row: dict, obs: Observation | None) -> None:
        stamp = fx.timestamp(log_ns)
        tip_mm = np.asarray(obs.tip_mm if obs is not None else
                            [row.get("tip_x_mm", 0.0), row.get("tip_y_mm", 0.0),
                             row.get("tip_z_mm", 0.0)], dtype=float)
        backbone = None if obs is None else obs.backbone_mm
        self._add("/tf", log_ns, fx.tip_transform(stamp, tip_mm, backbone))
        key = (row.get("condition"), row["seed"], row["episode"])
        entities = fx.robot_entities(stamp, row, tip_mm, backbone)
        entities += fx.rod_entities(stamp, self.scene, row, backbone)
        if key not in self._static_for:  # static geometry once per episode keeps files small
            entities += fx.foam_entities(stamp, self.scene)
            self._static_for.add(key)
        self._add("/scene", log_ns, {"deletions": [], "entities": entities})

    def set_condition_order(self, conditions: list[str]) -> None:
        """Record the order of the run's conditions (metadata ``order``): stacked conditions
        interleave their rows, and a reader puts them back in this order."""
        if self._closed:
            raise RuntimeError(f"recorder for {self.path} is closed")
        self._writer.add_metadata("order", {"conditions": orjson.dumps(list(conditions)).decode()})

    def close(self) -> None:
        """Finish the file (summary, indexes, footer) and close it; idempotent."""
        if not self._closed:
            self._closed = True
            try:
                self._writer.finish()
            finally:
                self._file.close()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -- reading ----------------------------------------------------------------------------
def _scan(path: str | os.PathLike, recover: bool, topics: tuple[str, ...]
          ) -> tuple[dict[str, list[dict]], dict[str, dict[str, str]]]:
    """Messages (decoded JSON) of ``topics`` and metadata records, in file order."""
    messages: dict[str, list[dict]] = {t: [] for t in topics}
    metadata: dict[str, dict[str, str]] = {}
    topic_of: dict[int, str] = {}
    try:
        with open(path, "rb") as f:
            complete = False
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Channel):
                    topic_of[rec.id] = rec.topic
                elif isinstance(rec, Message) and topic_of.get(rec.channel_id) in messages:
                    messages[topic_of[rec.channel_id]].append(orjson.loads(rec.data))
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Footer):
                    complete = True
            if not complete:
                raise EOFError("no footer")
    except OSError:
        raise
    except Exception as exc:  # a damaged file fails in many ways (struct, zstd, CRC, EOF)
        counts = ", ".join(f"{len(v)} {t}" for t, v in messages.items())
        reason = f"{type(exc).__name__}: {exc}" if str(exc) else "unexpected end of data"
        detail = f"{path}: truncated or corrupt MCAP file ({reason})"
        if not recover:
            raise McapReadError(
                f"{detail}. To keep the messages written before the damage ({counts}), "
                "call read_steps, read_episodes or read_metadata with recover=True.") from exc
        warnings.warn(f"{detail}; recovered {counts}", RuntimeWarning, stacklevel=3)
    return messages, metadata


def _frame(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame; ``null`` (a non-finite float on the way in) is NaN again."""
    frame = pd.DataFrame(rows)
    for col in frame.columns[[dtype is np.dtype(object) for dtype in frame.dtypes]]:
        values = frame[col].dropna()
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            frame[col] = frame[col].astype(float)
    return frame


def read_steps(path: str | os.PathLike, recover: bool = False) -> pd.DataFrame:
    """One row per ``/step`` message, in the order written; columns are the row keys."""
    return _frame(_scan(path, recover, ("/step",))[0]["/step"])


def read_episodes(path: str | os.PathLike, recover: bool = False) -> pd.DataFrame:
    """One row per ``/episode`` summary, in the order written."""
    return _frame(_scan(path, recover, ("/episode",))[0]["/episode"])


def read_metadata(path: str | os.PathLike, recover: bool = False) -> dict[str, Any]:
    """``{"config", "cache_key", "source", "versions", "scene", **free keys}`` of a run,
    and ``condition_order`` where the file records one."""
    records = _scan(path, recover, ())[1]
    if "run" not in records:
        raise McapReadError(f"{path}: no madqn run metadata in this MCAP file")
    run = dict(records["run"])
    out: dict[str, Any] = {"source": run.pop("source"), "cache_key": run.pop("cache_key")}
    out["config"] = orjson.loads(records.get("config", {}).get("json", "{}"))
    out["scene"] = orjson.loads(records.get("scene", {}).get("json", "{}"))
    out["versions"] = dict(records.get("versions", {}))
    if "order" in records:
        out["condition_order"] = orjson.loads(records["order"]["conditions"])
    out.update({k: orjson.loads(v) for k, v in run.items()})
    return out


class FileCheckpoints:
    """A run's checkpoints (:mod:`madqn.checkpoint`) in one file, replaced atomically at
    every save (written beside it, then renamed), so a run killed while saving keeps the
    previous one; read with ``torch.load(..., weights_only=True)``."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    def load(self) -> dict | None:
        import torch

        if not self.path.exists():
            return None
        try:
            return torch.load(self.path, weights_only=True)
        except Exception as exc:  # torch's errors for a damaged file do not name it
            raise RuntimeError(f"cannot read the checkpoint {self.path} ({type(exc).__name__}: "
                               f"{exc}); delete it to start the run afresh") from exc

    def save(self, state: dict) -> None:
        import torch

        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        torch.save(state, tmp)
        os.replace(tmp, self.path)
