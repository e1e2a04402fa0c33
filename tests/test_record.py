"""MCAP recorder and reader: round trip, schemas, metadata, Foxglove channels, damage."""

from __future__ import annotations

import numpy as np
import orjson
import pandas as pd
import pytest
from mcap.reader import make_reader

from madqn.record import (
    EPISODE_FIELDS,
    STEP_FIELDS,
    McapReadError,
    McapRecorder,
    read_episodes,
    read_metadata,
    read_steps,
)
from madqn.robot.cc import CCPlant

META = {"config": {"plant": {"name": "cc"}, "shield": {"K_mm": 2.0, "beta": 0.1}, "seeds": [0, 1]},
        "cache_key": "0123456789", "stage": "foam", "condition": "shield_on"}
SCENE = {"foam": {"z0_mm": 25.0, "amplitude_mm": 3.0, "wavelength_mm": 20.0, "extent_mm": 30.0},
         "rod": {"length_mm": 40.0}}


def _run(path, n_seeds=2, n_episodes=2, n_steps=60, viz_every=5, chunk_size=256 * 1024):
    """Drive the CC plant with random pulls; return the rows written."""
    rng = np.random.default_rng(7)
    steps, episodes = [], []
    with McapRecorder(path, META, "cc", scene=SCENE, viz_every=viz_every,
                      chunk_size=chunk_size) as rec:
        for seed in range(n_seeds):
            plant = CCPlant()
            plant.reset(seed)
            for ep in range(n_episodes):
                for k in range(n_steps):
                    obs = plant.step(rng.choice([-0.2, -0.1, 0.1, 0.2], size=2))
                    row = {f: float(rng.normal() * 10.0 ** rng.integers(-12, 6))
                           for f, t in STEP_FIELDS.items() if t == "number"}
                    row.update(seed=seed, episode=ep, step=k, t_s=obs.t_s, phase="train",
                               tip_x_mm=obs.tip_mm[0], tip_y_mm=obs.tip_mm[1],
                               tip_z_mm=obs.tip_mm[2], contact_N=float(k % 7 == 0),
                               condition="shield_on", controller="madqn", stage="foam")
                    row = {key: row[key] for key in (*STEP_FIELDS, "condition", "controller",
                                                     "stage")}
                    rec.on_step(row, obs)
                    steps.append(row)
                summary = {"seed": seed, "episode": ep, "steps": n_steps,
                           "final_error_mm": float(rng.random()), "mean_error_mm": 1 / 3,
                           "reward_pitch": -12.5, "reward_yaw": float(rng.normal()),
                           "terminated": bool(ep % 2), "wall_s": 0.25, "sim_s": 3.0,
                           "controller": "madqn"}
                rec.on_episode(summary)
                episodes.append(summary)
                plant.home()
    return steps, episodes


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    steps, episodes = _run(path)
    return path, steps, episodes


def _validate(value, schema, where="$"):
    """A small JSON-schema checker for the keywords these schemas use."""
    kinds = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else types
        ok = any((t == "number" and isinstance(value, int | float) and not isinstance(value, bool))
                 or (t == "integer" and isinstance(value, int) and not isinstance(value, bool))
                 or (t in kinds and isinstance(value, kinds[t])) for t in types)
        assert ok, f"{where}: {value!r} is not {types}"
    if "oneOf" in schema:
        assert sum(s.get("const") == value for s in schema["oneOf"]) == 1, f"{where}: {value!r}"
    if "minimum" in schema:
        assert value >= schema["minimum"], where
    if "maximum" in schema:
        assert value <= schema["maximum"], where
    if isinstance(value, dict):
        for key in schema.get("required", []):
            assert key in value, f"{where}: missing {key}"
        for key, item in value.items():
            sub = schema.get("properties", {}).get(key, schema.get("additionalProperties", {}))
            assert sub is not False, f"{where}: unexpected {key}"
            _validate(item, sub, f"{where}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            _validate(item, schema["items"], f"{where}[{i}]")


def _messages(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        out = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((schema, channel, message))
    return summary, out


def test_steps_and_episodes_round_trip_bit_exactly(run):
    path, steps, episodes = run
    frame = read_steps(path)
    assert list(frame.columns) == list(steps[0])
    pd.testing.assert_frame_equal(frame, pd.DataFrame(steps))
    assert np.array_equal(frame["true_tip_x_mm"].to_numpy(),
                          np.array([r["true_tip_x_mm"] for r in steps]))
    pd.testing.assert_frame_equal(read_episodes(path), pd.DataFrame(episodes))


def test_non_finite_values_read_back_as_nan(tmp_path):
    path = tmp_path / "nan.mcap"
    rows = [{"seed": 0, "episode": 0, "step": k, "t_s": 0.05 * k, "epsilon": float("nan")}
            for k in range(3)]
    with McapRecorder(path, {}, "twin", viz_every=0) as rec:
        for row in rows:
            rec.on_step(row)
    pd.testing.assert_frame_equal(read_steps(path), pd.DataFrame(rows))


def test_schemas_registered_and_messages_valid(run):
    path, steps, _ = run
    summary, topics = _messages(path)
    by_topic = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    expected = {"/step": "madqn.Step", "/episode": "madqn.Episode",
                "/tf": "foxglove.FrameTransform", "/scene": "foxglove.SceneUpdate"}
    assert {t: s.name for t, s in by_topic.items()} == expected
    for topic, schema in by_topic.items():
        assert schema.encoding == "jsonschema"
        body = orjson.loads(schema.data)
        assert body["type"] == "object" and body["title"] == expected[topic]
        for _, channel, message in topics[topic]:
            assert channel.message_encoding == "json"
            _validate(orjson.loads(message.data), body, topic)
    step_schema = orjson.loads(by_topic["/step"].data)
    assert step_schema["$schema"].startswith("https://json-schema.org/")
    assert set(STEP_FIELDS) <= set(step_schema["properties"])
    assert set(EPISODE_FIELDS) <= set(orjson.loads(by_topic["/episode"].data)["properties"])
    with pytest.raises(AssertionError):  # the checker does reject a wrong row
        _validate({"seed": "zero", "episode": 0, "step": 0, "t_s": 0.0}, step_schema)


def test_metadata_round_trip(run):
    meta = read_metadata(run[0])
    assert meta["config"] == META["config"]
    assert meta["cache_key"] == META["cache_key"]
    assert meta["source"] == "cc"
    assert meta["stage"] == "foam" and meta["condition"] == "shield_on"
    assert meta["scene"] == SCENE
    assert set(meta["versions"]) >= {"numpy", "torch", "mcap", "python"}
    assert meta["versions"]["numpy"] == np.__version__


def test_foxglove_channels_every_viz_step_in_time_order(run):
    path, steps, _ = run
    _, topics = _messages(path)
    n_viz = sum(r["step"] % 5 == 0 for r in steps)
    assert len(topics["/tf"]) == len(topics["/scene"]) == n_viz
    for topic in ("/step", "/episode", "/tf", "/scene"):
        times = [m.log_time for _, _, m in topics[topic]]
        assert times == sorted(times), topic
    assert len(set(m.log_time for _, _, m in topics["/step"])) == len(steps)
    scene = orjson.loads(topics["/scene"][0][2].data)
    ents = {e["id"]: e for e in scene["entities"]}
    assert {"robot", "target", "foam", "rod"} <= set(ents)
    assert len(ents["robot"]["lines"][0]["points"]) == 17  # the CC plant's backbone
    assert ents["foam"]["triangles"][0]["indices"]
    first_tip = ents["robot"]["spheres"][0]["pose"]["position"]
    assert first_tip["x"] == pytest.approx(steps[0]["tip_x_mm"] * 1e-3)
    later = orjson.loads(topics["/scene"][1][2].data)
    assert "foam" not in {e["id"] for e in later["entities"]}  # static geometry once an episode
    tf = orjson.loads(topics["/tf"][0][2].data)
    assert (tf["parent_frame_id"], tf["child_frame_id"]) == ("world", "tip")


def test_zstd_chunks(tmp_path):
    path = tmp_path / "z.mcap"
    _run(path, n_seeds=1, chunk_size=8 * 1024)
    summary, _ = _messages(path)
    assert len(summary.chunk_indexes) > 1
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert sum(c.compressed_size for c in summary.chunk_indexes) < sum(
        c.uncompressed_size for c in summary.chunk_indexes) / 2


def test_truncated_file_errors_and_recovers_prefix(tmp_path):
    path = tmp_path / "cut.mcap"
    steps, _ = _run(path, n_seeds=1, n_episodes=3, chunk_size=8 * 1024)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(McapReadError, match="cut.mcap"):
        read_steps(path)
    with pytest.raises(McapReadError, match="cut.mcap"):
        read_episodes(path)
    with pytest.warns(RuntimeWarning, match="cut.mcap"):
        part = read_steps(path, recover=True)
    assert 0 < len(part) < len(steps)
    pd.testing.assert_frame_equal(part, pd.DataFrame(steps[: len(part)]))
    with pytest.warns(RuntimeWarning):
        assert read_metadata(path, recover=True)["cache_key"] == META["cache_key"]


def test_corrupt_byte_is_detected(tmp_path):
    path = tmp_path / "flip.mcap"
    _run(path, n_seeds=1, n_episodes=1, chunk_size=8 * 1024)
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(McapReadError, match="flip.mcap"):
        read_steps(path)


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="valid names"):
        McapRecorder(tmp_path / "a.mcap", {}, "robot")
    with McapRecorder(tmp_path / "b.mcap", {}, "cc") as rec:
        with pytest.raises(ValueError, match="missing required fields: t_s"):
            rec.on_step({"seed": 0, "episode": 0, "step": 0})
        with pytest.raises(ValueError, match="'tip'"):
            rec.on_step({"seed": 0, "episode": 0, "step": 0, "t_s": 0.0, "tip": np.zeros(3)})


@pytest.mark.parametrize("scene, present", [
    ({"scene": "rod", "foam": None,
      "rod": {"disk": 8, "direction": [0.0, -1.0, 0.0], "contact_point_mm": None}}, {"rod"}),
    ({"scene": "foam", "rod": None,
      "foam": {"origin_mm": [0.0, 8.0, 28.0], "u_axis": [1.0, 0.0, 0.0],
               "v_axis": [0.0, 0.0, 1.0], "normal": [0.0, -1.0, 0.0], "amplitude_mm": 3.0,
               "wavelength_mm": 20.0, "extent_mm": [60.0, 40.0]}}, {"foam"}),
    ({"foam": True}, {"foam"}),
    (None, set()),
])
def test_scene_descriptions_are_drawn_tolerantly(tmp_path, scene, present):
    path = tmp_path / "s.mcap"
    plant = CCPlant()
    obs = plant.reset(0)
    with McapRecorder(path, {}, "twin", scene=scene, viz_every=1) as rec:
        rec.on_step({"seed": 0, "episode": 0, "step": 0, "t_s": 0.0, "contact_N": 2.0}, obs)
    _, topics = _messages(path)
    ents = {e["id"]: e for e in orjson.loads(topics["/scene"][0][2].data)["entities"]}
    assert set(ents) - {"robot"} == present
    if "foam" in present and scene.get("foam") is not True:
        pts = np.array([[p["x"], p["y"], p["z"]] for p in ents["foam"]["triangles"][0]["points"]])
        height = -(pts[:, 1] - 8e-3)  # along the outward normal -y, in metres
        assert np.all(np.abs(height) <= 3e-3 + 1e-12) and np.ptp(pts[:, 0]) == pytest.approx(0.06)
        assert np.ptp(pts[:, 2]) == pytest.approx(0.04)
    if "rod" in present:
        cyl = ents["rod"]["cylinders"][0]
        assert cyl["color"]["r"] > 0.8  # contact_N > 0: drawn as pushing
        # the rod lies on the +y side of disk 8 and pushes along -y
        assert cyl["pose"]["position"]["y"] > obs.backbone_mm[8][1] * 1e-3


def test_foam_is_drawn_once_per_seed_and_episode_when_seeds_interleave(tmp_path):
    # the control loop writes seed 0, seed 1, seed 0, ... step by step
    path = tmp_path / "interleaved.mcap"
    plants = [CCPlant() for _ in range(2)]
    with McapRecorder(path, META, "cc", scene=SCENE, viz_every=1) as rec:
        obs = [p.reset(s) for s, p in enumerate(plants)]
        for k in range(20):
            for seed, plant in enumerate(plants):
                obs[seed] = plant.step(np.array([0.1, -0.1]))
                row = {f: 0.0 for f, t in STEP_FIELDS.items() if t == "number"}
                row.update(seed=seed, episode=0, step=k, t_s=obs[seed].t_s, phase="track",
                           tip_x_mm=obs[seed].tip_mm[0], tip_y_mm=obs[seed].tip_mm[1],
                           tip_z_mm=obs[seed].tip_mm[2])
                rec.on_step({key: row[key] for key in STEP_FIELDS}, obs[seed])
    _, topics = _messages(path)
    foams = [orjson.loads(m.data) for _, _, m in topics["/scene"]]
    drawn = [any(e["id"] == "foam" for e in s["entities"]) for s in foams]
    assert len(drawn) == 40 and sum(drawn) == 2
