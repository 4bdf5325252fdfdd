"""MCAP recordings of a run with Foxglove's own message schemas (JSON encoding).

A file holds, on these channels (``<robot>`` is each robot's name, times are the run's):

=============================== ======================== ===================================
channel                         schema                   content
=============================== ======================== ===================================
``/robots/<robot>/pose``        ``foxglove.PoseInFrame`` pose at every step (frame ``map``)
``/robots/<robot>/command``     ``perimctl.Command``     ``v``, ``w`` held from that step
``/robots/<robot>/tracking``    ``perimctl.Tracking``    ``e_x, e_y, e_theta`` (Eq. 3.10),
                                                         the position error, phase and
                                                         perimeter
``/paths``                      ``foxglove.SceneUpdate`` every robot's path so far (1 Hz)
``/perimeters``                 ``foxglove.SceneUpdate`` the fitted curves at each snapshot
``/events``                     ``foxglove.Log``         merges, splits, swaps (and, from
                                                         the bridge, its status lines)
=============================== ======================== ===================================

Foxglove's 3D panel draws the poses, paths and perimeters, its Plot panel the commands and
tracking errors (e.g. ``/robots/red/tracking.position_error``), its Log panel the events.
The ``perimctl.*`` schemas are small JSON schemas of ours (Foxglove plots any numeric
field). The file's ``perimctl`` metadata record keeps scenario, seed, step and robot names.

A file is written atomically (:func:`perimctl._io.atomic_path`): a reader never sees half
of it.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_path
from ..errors import InputError
from ..sim.result import SimulationResult

__all__ = ["CHANNELS", "McapRecording", "check_recordable", "read_mcap", "write_mcap"]

_FRAME = "map"
_PATH_PERIOD = 1.0  # s between path updates
_PATH_POINTS = 400  # most points per path update and robot

_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_COLOR = {"type": "object", "properties": {k: {"type": "number"} for k in "rgba"}}

#: JSON schema of every channel's message type.
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame",
        "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
    },
    "foxglove.SceneUpdate": {
        "title": "foxglove.SceneUpdate",
        "type": "object",
        "properties": {
            "deletions": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "timestamp": _TIME,
                        "type": {"type": "integer"},
                        "id": {"type": "string"},
                    },
                },
            },
            "entities": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "timestamp": _TIME,
                        "frame_id": {"type": "string"},
                        "id": {"type": "string"},
                        "frame_locked": {"type": "boolean"},
                        "lines": {
                            "type": "array",
                            "items": {
                                "type": "object",
                                "properties": {
                                    "type": {"type": "integer"},
                                    "pose": _POSE,
                                    "thickness": {"type": "number"},
                                    "scale_invariant": {"type": "boolean"},
                                    "points": {"type": "array", "items": _VEC3},
                                    "color": _COLOR,
                                },
                            },
                        },
                        "texts": {
                            "type": "array",
                            "items": {
                                "type": "object",
                                "properties": {
                                    "pose": _POSE,
                                    "billboard": {"type": "boolean"},
                                    "font_size": {"type": "number"},
                                    "scale_invariant": {"type": "boolean"},
                                    "color": _COLOR,
                                    "text": {"type": "string"},
                                },
                            },
                        },
                    },
                },
            },
        },
    },
    "foxglove.Log": {
        "title": "foxglove.Log",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "level": {"type": "integer"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer"},
        },
    },
    "perimctl.Command": {
        "title": "perimctl.Command",
        "type": "object",
        "properties": {"timestamp": _TIME, "v": {"type": "number"}, "w": {"type": "number"}},
    },
    "perimctl.Tracking": {
        "title": "perimctl.Tracking",
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "e_x": {"type": ["number", "null"]},
            "e_y": {"type": ["number", "null"]},
            "e_theta": {"type": ["number", "null"]},
            "position_error": {"type": ["number", "null"]},
            "phase": {"type": "string"},
            "perimeter": {"type": "string"},
        },
    },
}

#: Channel name patterns and their schema (``{robot}`` is each robot's name).
CHANNELS: dict[str, str] = {
    "/robots/{robot}/pose": "foxglove.PoseInFrame",
    "/robots/{robot}/command": "perimctl.Command",
    "/robots/{robot}/tracking": "perimctl.Tracking",
    "/paths": "foxglove.SceneUpdate",
    "/perimeters": "foxglove.SceneUpdate",
    "/events": "foxglove.Log",
}

_PALETTE = (
    (0.85, 0.1, 0.1, 1.0),
    (0.1, 0.45, 0.85, 1.0),
    (0.1, 0.65, 0.25, 1.0),
    (0.9, 0.55, 0.0, 1.0),
)


def _ns(t: float) -> int:
    return round(t * 1e9)


def _stamp(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _num(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _pose(x: float, y: float, th: float) -> dict[str, Any]:
    return {
        "position": {"x": float(x), "y": float(y), "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(th / 2), "w": math.cos(th / 2)},
    }


def _line(points: np.ndarray, colour: tuple[float, ...], *, closed: bool, width: float) -> dict:
    pts = [{"x": float(x), "y": float(y), "z": 0.0} for x, y in points]
    if closed and pts:
        pts.append(pts[0])
    r, g, b, a = colour
    return {
        "type": 0,  # LINE_STRIP
        "pose": _pose(0.0, 0.0, 0.0),
        "thickness": width,
        "scale_invariant": False,
        "points": pts,
        "color": {"r": r, "g": g, "b": b, "a": a},
    }


def _log(t: float, message: str, level: int = 2) -> dict[str, Any]:
    return {"timestamp": _stamp(t), "level": level, "message": message, "name": "perimctl",
            "file": "", "line": 0}  # fmt: skip


def _segments(source: Any) -> list[tuple[float, SimulationResult]]:
    if isinstance(source, SimulationResult):
        return [(0.0, source)]
    segs = [(float(t0), r) for t0, r in source]
    if not segs or not all(isinstance(r, SimulationResult) for _, r in segs):
        raise InputError("recording", "needs a SimulationResult or (start time, result) segments")
    return segs


def check_recordable(result: SimulationResult, what: str) -> None:
    """Refuse a run whose poses or commands are not all finite (JSON has no NaN).

    A simulation and the bridge log finite poses and commands only, so a NaN or an
    infinity in them is a corrupt input (an edited or damaged log), refused before
    anything is written rather than recorded as invalid JSON.

    Parameters
    ----------
    result : SimulationResult
        The run (or one segment of a bridge run).
    what : str
        The input as the message names it (``"log 'runs/a/log.npz'"``).

    Raises
    ------
    perimctl.CorruptFileError
        ``"<what>: poses: nan at step 3 of robot 'r' (a run logs finite poses only)"``.

    Examples
    --------
    >>> import dataclasses
    >>> import numpy as np
    >>> from perimctl.sim.result import _example_result
    >>> res = _example_result()
    >>> check_recordable(res, "log 'a.npz'")
    >>> poses = res.poses.copy()
    >>> poses[1, 0, 0] = np.nan
    >>> try:
    ...     check_recordable(dataclasses.replace(res, poses=poses), "log 'a.npz'")
    ... except InputError as err:
    ...     print(err)
    log 'a.npz': poses: nan at step 1 of robot 'r' (a run logs finite poses only)
    """
    from ..errors import CorruptFileError

    for key in ("poses", "commands"):
        values = np.asarray(getattr(result, key), dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            k, r = (int(i) for i in np.argwhere(bad)[0][:2])
            name = result.robot_names[r] if r < len(result.robot_names) else str(r)
            raise CorruptFileError(
                what,
                f"{key}: {float(values[k, r][bad[k, r]][0])!r} at step {k} of robot {name!r} "
                f"(a run logs finite {key} only)",
            )


def _messages(segs: list[tuple[float, SimulationResult]], extra: Sequence[tuple[float, str]]):
    """Every ``(time, topic, message dict)`` of the recording."""
    out: list[tuple[float, str, dict[str, Any]]] = []
    names: list[str] = []
    for _, res in segs:
        for n in res.robot_names:
            if n not in names:
                names.append(n)
    for t0, res in segs:
        T = res.assigned.shape[0]
        times = t0 + np.asarray(res.time, dtype=float)
        ids = np.array([*res.perimeter_ids, ""], dtype=object)
        phase_names = np.array(res.phase_names, dtype=object)
        pos_err = np.hypot(res.errors[..., 0], res.errors[..., 1])
        for r, name in enumerate(res.robot_names):
            for k in range(T):
                t = float(times[k])
                x, y, th = res.poses[k, r]
                out.append(
                    (
                        t,
                        f"/robots/{name}/pose",
                        {"timestamp": _stamp(t), "frame_id": _FRAME, "pose": _pose(x, y, th)},
                    )
                )
                v, w = res.commands[k, r]
                out.append(
                    (
                        t,
                        f"/robots/{name}/command",
                        {"timestamp": _stamp(t), "v": _num(v), "w": _num(w)},
                    )
                )
                ex, ey, eth = res.errors[k, r]
                out.append((t, f"/robots/{name}/tracking", {
                    "timestamp": _stamp(t), "e_x": _num(ex), "e_y": _num(ey),
                    "e_theta": _num(eth), "position_error": _num(pos_err[k, r]),
                    "phase": str(phase_names[res.phase[k, r]]),
                    "perimeter": str(ids[res.assigned[k, r]]),
                }))  # fmt: skip
        # paths so far, once per _PATH_PERIOD
        every = max(1, round(_PATH_PERIOD / res.dt))
        for k in [*range(0, T, every), *([T - 1] if (T - 1) % every else [])]:
            t = float(times[k])
            ents = []
            for r, name in enumerate(res.robot_names):
                p = res.poses[: k + 1, r, :2]
                p = p[:: max(1, len(p) // _PATH_POINTS)]
                col = _PALETTE[names.index(name) % len(_PALETTE)]
                line = _line(p, col, closed=False, width=0.03)
                ents.append({"timestamp": _stamp(t), "frame_id": _FRAME, "id": f"path/{name}",
                             "frame_locked": False, "lines": [line], "texts": []})  # fmt: skip
            out.append((t, "/paths", {"deletions": [], "entities": ents}))
        for snap in res.snapshots:
            t = t0 + float(snap.t)
            ents = []
            for pid, c in snap.calculated.items():
                c = np.asarray(c)
                cx, cy = np.asarray(snap.samples[pid]).mean(axis=0)
                ents.append({
                    "timestamp": _stamp(t), "frame_id": _FRAME, "id": f"perimeter/{pid}",
                    "frame_locked": False,
                    "lines": [_line(c, (0.3, 0.3, 0.3, 1.0), closed=True, width=0.04)],
                    "texts": [{"pose": _pose(cx, cy, 0.0), "billboard": True, "font_size": 14.0,
                               "scale_invariant": True,
                               "color": {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0}, "text": pid}],
                })  # fmt: skip
            out.append(
                (
                    t,
                    "/perimeters",
                    {
                        "deletions": [{"timestamp": _stamp(t), "type": 1, "id": ""}],
                        "entities": ents,
                    },
                )
            )
        for e in res.events:
            t = t0 + float(e.t)
            out.append(
                (t, "/events", _log(t, f"{e.kind}: {' '.join(e.before)} -> {' '.join(e.after)}"))
            )
        for s in res.swaps:
            t = t0 + float(s.t)
            out.append((t, "/events", _log(t, f"swap: {s.robot} {s.before} -> {s.after}")))
    for t, text in extra:
        out.append((float(t), "/events", _log(float(t), text)))
    return names, out


def write_mcap(
    path: str | os.PathLike[str],
    source: SimulationResult | Sequence[tuple[float, SimulationResult]],
    *,
    messages: Sequence[tuple[float, str]] = (),
) -> Path:
    """Write a run as an MCAP file Foxglove opens (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        Target file (written atomically; its directory must exist).
    source : SimulationResult or sequence of (float, SimulationResult)
        One run, or the segments of a bridge run (start time of each, in s).
    messages : sequence of (float, str)
        Extra ``(time, text)`` lines for the ``/events`` channel.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    perimctl.InputError
        A run with non-finite poses or commands (:func:`check_recordable`), or a target
        that cannot be written (one line naming it).
    """
    segs = _segments(source)
    for i, (_, res) in enumerate(segs):
        check_recordable(res, "recording" if len(segs) == 1 else f"recording segment {i}")
    names, msgs = _messages(segs, messages)
    msgs.sort(key=lambda m: m[0])  # (stable: same-time messages keep their order)
    first = segs[0][1]
    meta = {
        "scenario": first.scenario,
        "seed": str(first.seed),
        "dt": repr(float(first.dt)),
        "robot_names": json.dumps(names),
        "segments": json.dumps([t0 for t0, _ in segs]),
    }
    target = Path(path)
    try:
        _write(target, names, msgs, meta)
    except OSError as err:
        raise InputError(f"recording {str(path)!r}", f"cannot write: {_oserror(err)}") from None
    return target


def _oserror(err: OSError) -> str:
    return (err.strerror or str(err)).lower()


def _write(
    target: Path,
    names: list[str],
    msgs: list[tuple[float, str, dict[str, Any]]],
    meta: dict[str, str],
) -> None:
    """Write the sorted messages to ``target`` atomically (valid JSON, no NaN)."""
    from mcap.writer import Writer

    with atomic_path(target) as tmp, open(tmp, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="perimctl")
        sid = {
            name: w.register_schema(name, "jsonschema", json.dumps(s).encode())
            for name, s in SCHEMAS.items()
        }
        chans: dict[str, int] = {}
        for pattern, schema in CHANNELS.items():
            for topic in (
                {pattern.format(robot=n) for n in names} if "{robot}" in pattern else [pattern]
            ):
                chans[topic] = w.register_channel(topic, "json", sid[schema])
        w.add_metadata("perimctl", meta)
        for seq, (t, topic, m) in enumerate(msgs):
            ns = _ns(t)
            data = json.dumps(m, separators=(",", ":"), allow_nan=False).encode()
            w.add_message(chans[topic], ns, data, ns, seq)
        w.finish()


@dataclass(frozen=True, eq=False)
class McapRecording:
    """A recording read back by :func:`read_mcap` (arrays per robot, in recording order).

    Attributes
    ----------
    metadata : dict
        The ``perimctl`` metadata record.
    robot_names : tuple of str
    time : (T,) array
        Times of the pose messages of the first robot (s).
    poses, commands, errors : (T, R, 3), (T, R, 2), (T, R, 3) arrays
        From the pose, command and tracking channels (NaN for ``null``).
    phases, assigned : (T, R) arrays of str
    perimeters : dict of float to dict of str to (m, 2) array
        Time of each perimeter update -> the curves drawn.
    events : list of (float, str)
    schemas : dict of str to str
        Channel -> schema name.
    """

    metadata: dict[str, str]
    robot_names: tuple[str, ...]
    time: np.ndarray
    poses: np.ndarray
    commands: np.ndarray
    errors: np.ndarray
    phases: np.ndarray
    assigned: np.ndarray
    perimeters: dict[float, dict[str, np.ndarray]] = field(repr=False)
    events: list[tuple[float, str]] = field(default_factory=list)
    schemas: dict[str, str] = field(default_factory=dict)


def _f(x: Any) -> float:
    return np.nan if x is None else float(x)


def read_mcap(path: str | os.PathLike[str]) -> McapRecording:
    """Read a file of :func:`write_mcap` back (with the ``mcap`` reader)."""
    from mcap.reader import make_reader

    per: dict[str, dict[str, list]] = {}
    perims: dict[float, dict[str, np.ndarray]] = {}
    events: list[tuple[float, str]] = []
    schemas: dict[str, str] = {}
    meta: dict[str, str] = {}
    try:
        fh = open(path, "rb")
    except OSError as err:
        raise InputError(f"recording {str(path)!r}", f"cannot read: {err.strerror}") from None
    with fh:
        reader = make_reader(fh)
        for rec in reader.iter_metadata():
            if rec.name == "perimctl":
                meta = dict(rec.metadata)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            schemas[channel.topic] = schema.name if schema is not None else ""
            m = json.loads(message.data)
            t = message.log_time * 1e-9
            topic = channel.topic
            if topic.startswith("/robots/"):
                name, kind = topic.split("/")[2:4]
                d = per.setdefault(name, {"t": [], "pose": [], "command": [], "tracking": []})
                if kind == "pose":
                    p, q = m["pose"]["position"], m["pose"]["orientation"]
                    d["t"].append(t)
                    d["pose"].append((p["x"], p["y"], 2 * math.atan2(q["z"], q["w"])))
                elif kind == "command":
                    d["command"].append((_f(m["v"]), _f(m["w"])))
                else:
                    d["tracking"].append(m)
            elif topic == "/perimeters":
                perims[round(t, 9)] = {
                    e["id"].split("/", 1)[1]: np.array(
                        [[p["x"], p["y"]] for p in e["lines"][0]["points"][:-1]]
                    )
                    for e in m["entities"]
                }
            elif topic == "/events":
                events.append((t, m["message"]))
    names = tuple(json.loads(meta.get("robot_names", "[]"))) or tuple(per)
    T = min((len(per[n]["t"]) for n in names if n in per), default=0)

    def stack(key: str, fn: Any) -> np.ndarray:
        return np.array([[fn(per[n][key][k]) for n in names] for k in range(T)])

    trk = lambda x: (_f(x["e_x"]), _f(x["e_y"]), _f(x["e_theta"]))  # noqa: E731
    poses = stack("pose", tuple) if T else np.zeros((0, len(names), 3))
    return McapRecording(
        metadata=meta,
        robot_names=names,
        time=np.array(per[names[0]]["t"][:T]) if names and T else np.zeros(0),
        poses=np.asarray(poses, dtype=float).reshape(T, len(names), 3),
        commands=np.asarray(stack("command", tuple) if T else [], dtype=float).reshape(
            T, len(names), 2
        ),
        errors=np.asarray(stack("tracking", trk) if T else [], dtype=float).reshape(
            T, len(names), 3
        ),
        phases=np.asarray(
            stack("tracking", lambda x: x["phase"]) if T else [], dtype=object
        ).reshape(T, len(names)),
        assigned=np.asarray(
            stack("tracking", lambda x: x["perimeter"]) if T else [], dtype=object
        ).reshape(T, len(names)),
        perimeters=perims,
        events=events,
        schemas=schemas,
    )
