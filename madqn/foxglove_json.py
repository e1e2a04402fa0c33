"""Foxglove's JSON message schemas and the 3D scene of a run (used by :mod:`madqn.record`).

The schemas follow Foxglove's published definitions (``foxglove.FrameTransform``,
``foxglove.SceneUpdate`` with its primitives); only the JSON encoding is used. Scene
geometry is built in metres (Foxglove's unit) from the project's millimetres; the plant
frame is ``world``: base at the origin, the straight robot along +z.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

MM = 1e-3  # metres per millimetre
ROBOT_RADIUS_MM = 4.0  # the 8 mm robot (paper, Section II-A)
_NUM = {"type": "number"}
_BOOL = {"type": "boolean"}
_STR = {"type": "string"}


def _obj(title: str, props: dict, required: list[str] | None = None) -> dict:
    return {"title": title, "type": "object", "properties": props,
            "required": list(props) if required is None else required}


def _time(title: str, signed: bool = False) -> dict:
    sec = {"type": "integer"} if signed else {"type": "integer", "minimum": 0}
    return {"type": "object", "title": title,
            "properties": {"sec": sec, "nsec": {"type": "integer", "minimum": 0,
                                                "maximum": 999_999_999}}}


def _array(items: dict) -> dict:
    return {"type": "array", "items": items}


_TIME, _DURATION = _time("time"), _time("duration", signed=True)
_VEC3 = _obj("foxglove.Vector3", {k: _NUM for k in "xyz"})
_POINT3 = _obj("foxglove.Point3", {k: _NUM for k in "xyz"})
_QUAT = _obj("foxglove.Quaternion", {k: _NUM for k in "xyzw"})
_COLOR = _obj("foxglove.Color", {k: _NUM for k in "rgba"})
_POSE = _obj("foxglove.Pose", {"position": _VEC3, "orientation": _QUAT})
_INDICES = _array({"type": "integer", "minimum": 0})


def _prim(name: str, **props: dict) -> dict:
    return _obj(f"foxglove.{name}", {"pose": _POSE, **props})


_PRIMITIVES = {
    "arrows": _prim("ArrowPrimitive", shaft_length=_NUM, shaft_diameter=_NUM, head_length=_NUM,
                    head_diameter=_NUM, color=_COLOR),
    "cubes": _prim("CubePrimitive", size=_VEC3, color=_COLOR),
    "spheres": _prim("SpherePrimitive", size=_VEC3, color=_COLOR),
    "cylinders": _prim("CylinderPrimitive", size=_VEC3, bottom_scale=_NUM, top_scale=_NUM,
                       color=_COLOR),
    "lines": _prim("LinePrimitive", type={"title": "foxglove.LinePrimitiveLineType", "oneOf": [
        {"title": "LINE_STRIP", "const": 0}, {"title": "LINE_LOOP", "const": 1},
        {"title": "LINE_LIST", "const": 2}]}, thickness=_NUM, scale_invariant=_BOOL,
        points=_array(_POINT3), color=_COLOR, colors=_array(_COLOR), indices=_INDICES),
    "triangles": _prim("TriangleListPrimitive", points=_array(_POINT3), color=_COLOR,
                       colors=_array(_COLOR), indices=_INDICES),
    "texts": _prim("TextPrimitive", billboard=_BOOL, font_size=_NUM, scale_invariant=_BOOL,
                   color=_COLOR, text=_STR),
    "models": _prim("ModelPrimitive", scale=_VEC3, color=_COLOR, override_color=_BOOL, url=_STR,
                    media_type=_STR, data={"type": "string", "contentEncoding": "base64"}),
}
_ENTITY = _obj("foxglove.SceneEntity", {
    "timestamp": _TIME, "frame_id": _STR, "id": _STR, "lifetime": _DURATION,
    "frame_locked": _BOOL,
    "metadata": _array(_obj("foxglove.KeyValuePair", {"key": _STR, "value": _STR})),
    **{k: _array(v) for k, v in _PRIMITIVES.items()}})
_DELETION = _obj("foxglove.SceneEntityDeletion", {
    "timestamp": _TIME,
    "type": {"title": "foxglove.SceneEntityDeletionType",
             "oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
    "id": _STR})
SCENE_UPDATE = _obj("foxglove.SceneUpdate",
                    {"deletions": _array(_DELETION), "entities": _array(_ENTITY)})
FRAME_TRANSFORM = _obj("foxglove.FrameTransform", {
    "timestamp": _TIME, "parent_frame_id": _STR, "child_frame_id": _STR,
    "translation": _VEC3, "rotation": _QUAT})


# -- message pieces ---------------------------------------------------------------------
def timestamp(log_ns: int) -> dict:
    return {"sec": int(log_ns // 1_000_000_000), "nsec": int(log_ns % 1_000_000_000)}


def _xyz(p_mm) -> dict:
    p = np.asarray(p_mm, dtype=float) * MM
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def _rgba(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": r, "g": g, "b": b, "a": a}


def quat_z_to(direction) -> dict:
    """Shortest rotation taking +z onto ``direction`` (3,), as a Foxglove quaternion."""
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if not np.isfinite(norm) or norm == 0.0:
        return {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
    d = d / norm
    if d[2] < -1.0 + 1e-12:  # antiparallel: any half-turn about a horizontal axis
        return {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}
    q = np.array([-d[1], d[0], 0.0, 1.0 + d[2]])
    q /= np.linalg.norm(q)
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _pose(p_mm, direction=(0.0, 0.0, 1.0)) -> dict:
    return {"position": _xyz(p_mm), "orientation": quat_z_to(direction)}


def entity(stamp: dict, entity_id: str, metadata: Mapping[str, Any] | None = None,
           **primitives: list) -> dict:
    """A ``foxglove.SceneEntity`` in ``world`` that stays until replaced (same id)."""
    out = {"timestamp": stamp, "frame_id": "world", "id": entity_id,
           "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
           "metadata": [{"key": str(k), "value": str(v)} for k, v in (metadata or {}).items()]}
    out.update({k: list(primitives.get(k, [])) for k in _PRIMITIVES})
    return out


def _tangent(backbone_mm: np.ndarray | None) -> np.ndarray:
    if backbone_mm is None or len(backbone_mm) < 2:
        return np.array([0.0, 0.0, 1.0])
    b = np.asarray(backbone_mm, dtype=float)
    return b[-1] - b[-2]


def tip_transform(stamp: dict, tip_mm: np.ndarray, backbone_mm: np.ndarray | None) -> dict:
    """``world -> tip`` frame: the tip position, +z along the backbone tangent."""
    return {"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": "tip",
            "translation": _xyz(tip_mm), "rotation": quat_z_to(_tangent(backbone_mm))}


def _sphere(p_mm, diameter_mm: float, color: dict) -> dict:
    return {"pose": _pose(p_mm), "size": _xyz([diameter_mm] * 3), "color": color}


def robot_entities(stamp: dict, row: Mapping[str, Any], tip_mm: np.ndarray,
                   backbone_mm: np.ndarray | None) -> list[dict]:
    """The backbone (line strip) with the tip sphere, and the target sphere at tip height."""
    lines = []
    if backbone_mm is not None:
        lines.append({"pose": _pose((0, 0, 0)), "type": 0, "thickness": 2 * ROBOT_RADIUS_MM * MM,
                      "scale_invariant": False,
                      "points": [_xyz(p) for p in np.asarray(backbone_mm, dtype=float)],
                      "color": _rgba(0.85, 0.85, 0.9, 0.8), "colors": [], "indices": []})
    label = {k: row[k] for k in ("seed", "episode", "step", "error_mm") if k in row}
    robot = entity(stamp, "robot", label, lines=lines,
                   spheres=[_sphere(tip_mm, 2.0, _rgba(0.2, 0.5, 1.0))])
    out = [robot]
    if "target_x_mm" in row and "target_y_mm" in row:
        target = (row["target_x_mm"], row["target_y_mm"], float(tip_mm[2]))
        out.append(entity(stamp, "target", spheres=[_sphere(target, 1.5, _rgba(0.1, 0.9, 0.2))]))
    return out


def _first(d: Mapping[str, Any], keys: tuple[str, ...], default: Any) -> Any:
    return next((d[k] for k in keys if k in d and d[k] is not None), default)


def _section(scene: Mapping[str, Any], name: str) -> dict | None:
    """``scene[name]`` as a dict: ``True`` or ``{}`` mean defaults, absent/falsy means none."""
    part = scene.get(name)
    if isinstance(part, Mapping):
        return dict(part)
    return {} if part is True else None


def _unit(v, default) -> np.ndarray:
    d = np.asarray(v if v is not None else default, dtype=float)
    n = float(np.linalg.norm(d))
    return d / n if np.isfinite(n) and n > 0 else np.asarray(default, dtype=float)


def foam_entities(stamp: dict, scene: Mapping[str, Any], n_grid: int = 17) -> list[dict]:
    """Egg-crate foam as a triangle list: ``p = o + U u + V v + h(U, V) n`` with
    ``h = A cos(2 pi U/lambda) cos(2 pi V/lambda)``.

    Takes either a height field over the x-y plane (``z0_mm``, ``center_mm``) or a tilted
    frame (``origin_mm``, ``u_axis``, ``v_axis``, ``normal``); ``extent_mm`` is the full
    side length (scalar or ``(u, v)``), centred on the origin.
    """
    foam = _section(scene, "foam")
    if foam is None:
        return []
    amp = float(_first(foam, ("amplitude_mm", "A_mm", "amplitude"), 3.5))
    lam = float(_first(foam, ("wavelength_mm", "lambda_mm", "wavelength"), 20.0))
    ext = np.resize(np.asarray(_first(foam, ("extent_mm", "size_mm"), 60.0), float), 2)
    cx, cy = np.resize(np.asarray(_first(foam, ("center_mm", "centre_mm"), 0.0), float), 2)
    z0 = float(_first(foam, ("z0_mm", "z_mm", "height_mm"), 0.0))
    origin = np.asarray(_first(foam, ("origin_mm",), (cx, cy, z0)), float)
    u = _unit(_first(foam, ("u_axis", "u"), None), (1.0, 0.0, 0.0))
    v = _unit(_first(foam, ("v_axis", "v"), None), (0.0, 1.0, 0.0))
    nrm = _unit(_first(foam, ("normal", "n"), None), np.cross(u, v))
    gu, gv = np.meshgrid(np.linspace(-ext[0] / 2, ext[0] / 2, n_grid),
                         np.linspace(-ext[1] / 2, ext[1] / 2, n_grid), indexing="ij")
    h = amp * np.cos(2 * np.pi * gu / lam) * np.cos(2 * np.pi * gv / lam)
    pts = origin + gu[..., None] * u + gv[..., None] * v + h[..., None] * nrm
    k = np.arange(n_grid * n_grid).reshape(n_grid, n_grid)[:-1, :-1].ravel()
    tri = np.stack([k, k + n_grid, k + 1, k + 1, k + n_grid, k + n_grid + 1], axis=-1).ravel()
    surface = {"pose": _pose((0, 0, 0)), "points": [_xyz(p) for p in pts.reshape(-1, 3)],
               "color": _rgba(0.95, 0.8, 0.35, 0.6), "colors": [],
               "indices": [int(i) for i in tri]}
    return [entity(stamp, "foam", {"amplitude_mm": amp, "wavelength_mm": lam},
                   triangles=[surface])]


def rod_entities(stamp: dict, scene: Mapping[str, Any], row: Mapping[str, Any],
                 backbone_mm: np.ndarray | None) -> list[dict]:
    """The rigid pusher rod as a cylinder along its push ``direction`` whose end touches
    the robot, red while it pushes (``contact_N > 0``).

    The contact point is ``contact_point_mm`` (or ``position_mm``) if given, else the
    backbone point of ``disk`` (of 16; default the middle one).
    """
    rod = _section(scene, "rod")
    if rod is None:
        return []
    diameter = float(_first(rod, ("diameter_mm",), 2 * float(_first(rod, ("radius_mm",), 1.5))))
    length = float(_first(rod, ("length_mm",), 30.0))
    push = _unit(_first(rod, ("direction", "axis"), None), (-1.0, 0.0, 0.0))
    contact = _first(rod, ("contact_point_mm", "position_mm", "point_mm"), None)
    if contact is None:
        if backbone_mm is None:
            return []
        pts = np.asarray(backbone_mm, dtype=float)
        disk = _first(rod, ("disk",), None)
        i = len(pts) // 2 if disk is None else round(float(disk) / 16 * (len(pts) - 1))
        contact = pts[int(np.clip(i, 0, len(pts) - 1))]
    centre = np.asarray(contact, float) - push * (ROBOT_RADIUS_MM + length / 2)
    touching = float(row.get("contact_N") or 0.0) > 0.0
    color = _rgba(0.9, 0.15, 0.1) if touching else _rgba(0.6, 0.6, 0.6, 0.7)
    cyl = {"pose": _pose(centre, push), "size": _xyz([diameter, diameter, length]),
           "bottom_scale": 1.0, "top_scale": 1.0, "color": color}
    return [entity(stamp, "rod", {"contact_N": row.get("contact_N", 0.0)}, cylinders=[cyl])]
