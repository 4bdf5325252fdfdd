"""A run log on disk: :meth:`perimctl.SimulationResult.save` and
:meth:`~perimctl.SimulationResult.load`, one ``.npz`` file with no pickled objects.

The per-step arrays are stored under their names (:data:`_ARRAYS`, plus ``hazard`` when
recorded); strings, events, swaps and the snapshot index as JSON text in a 0-d unicode
array ``meta``; snapshot coordinates concatenated into ``snap_samples`` /
``snap_calculated`` with an offset table; the boundary idleness log, when measured, as
:meth:`perimctl.sim.idleness.IdlenessLog.to_npz` writes it. Reading checks the file
(:func:`_check_log`) so that a reader meets only what a run records.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from perimctl.sim.result import SimulationResult, _example_result
>>> with tempfile.TemporaryDirectory() as d:
...     path = _example_result().save(Path(d) / "log.npz")
...     SimulationResult.load(path).perimeter_ids
('P0',)
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_write_bytes
from .idleness import IdlenessLog
from .result_records import EventRecord, PerimeterSnapshot, SwapRecord

if TYPE_CHECKING:
    from .result import SimulationResult

__all__: list[str] = []

_FORMAT = "perimctl-simulation-log/1"
_ARRAYS = ("time", "poses", "commands", "references", "errors", "assigned", "phase", "n_perimeters")


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _meta(res: SimulationResult) -> dict[str, Any]:
    """The JSON header of a saved log (``meta``)."""
    return {
        "format": _FORMAT,
        "scenario": res.scenario,
        "seed": int(res.seed),
        "dt": float(res.dt),
        "robot_names": list(res.robot_names),
        "robot_colours": list(res.robot_colours),
        "robot_radius": float(res.robot_radius),
        "v_max": float(res.v_max),
        "w_max": float(res.w_max),
        "perimeter_ids": list(res.perimeter_ids),
        "phase_names": list(res.phase_names),
        "events": [e.as_dict() for e in res.events],
        "swaps": [w.as_dict() for w in res.swaps],
        "wall_time": float(res.wall_time),
        "robot_models": [dict(m) for m in res.robot_models],
    }


def _save(res: SimulationResult, path: str | os.PathLike) -> Path:
    """Write ``res`` to ``path`` (:meth:`SimulationResult.save`)."""
    import io

    meta = _meta(res)
    index: list[dict[str, Any]] = []
    s_parts: list[np.ndarray] = []
    c_parts: list[np.ndarray] = []
    s_off = c_off = 0
    for snap in res.snapshots:
        # one [id, samples start, samples end, calculated start, calculated end] each
        table: list[list[str | int]] = []
        for pid in snap.samples:
            s, c = np.asarray(snap.samples[pid], float), np.asarray(snap.calculated[pid], float)
            table.append([pid, s_off, s_off + len(s), c_off, c_off + len(c)])
            s_parts.append(s.reshape(-1, 2))
            c_parts.append(c.reshape(-1, 2))
            s_off += len(s)
            c_off += len(c)
        index.append({"t": float(snap.t), "perimeters": table})
    meta["snapshots"] = index
    arrays = {name: np.asarray(getattr(res, name)) for name in _ARRAYS}
    if res.hazard is not None:
        arrays["hazard"] = np.asarray(res.hazard)
    arrays["snap_samples"] = np.concatenate(s_parts) if s_parts else np.zeros((0, 2))
    arrays["snap_calculated"] = np.concatenate(c_parts) if c_parts else np.zeros((0, 2))
    if res.idleness is not None:
        meta["idleness"], idle_arrays = res.idleness.to_npz()
        arrays.update(idle_arrays)
    arrays["meta"] = np.array(json.dumps(meta))
    buf = io.BytesIO()
    np.savez_compressed(buf, allow_pickle=False, **arrays)
    path = Path(path)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _load(cls: type[SimulationResult], path: str | os.PathLike) -> SimulationResult:
    """Read the log at ``path`` as a ``cls`` (:meth:`SimulationResult.load`)."""
    import zipfile
    import zlib

    from ..errors import CorruptFileError, InputError

    try:
        return _read(cls, path)
    except InputError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, KeyError, TypeError, ValueError) as err:
        raise CorruptFileError(
            f"log {str(path)!r}", f"truncated or corrupt ({type(err).__name__}: {err})"
        ) from None


def _read(cls: type[SimulationResult], path: str | os.PathLike) -> SimulationResult:
    """The log at ``path`` as a ``cls``; :class:`~perimctl.CorruptFileError` or
    :class:`~perimctl.InputError` (one line) where it is not one."""
    from ..errors import CorruptFileError, InputError

    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except OSError as err:
        raise InputError(f"log {str(path)!r}", f"cannot read: {err}") from None
    except ValueError:
        raise CorruptFileError(
            f"log {str(path)!r}", "is not a .npz archive (corrupt, or another kind of file)"
        ) from None
    try:
        meta = json.loads(str(data["meta"]))
    except (KeyError, ValueError):
        raise InputError(f"log {str(path)!r}", "is not a perimctl simulation log") from None
    if meta.get("format") != _FORMAT:
        raise InputError(f"log {str(path)!r}", f"unsupported format {meta.get('format')!r}")
    _check_log(f"log {str(path)!r}", meta, data)
    snaps = []
    for entry in meta["snapshots"]:
        s = {pid: _ro(data["snap_samples"][a:b]) for pid, a, b, _, _ in entry["perimeters"]}
        c = {pid: _ro(data["snap_calculated"][a:b]) for pid, _, _, a, b in entry["perimeters"]}
        snaps.append(PerimeterSnapshot(entry["t"], s, c))
    events = tuple(
        EventRecord(e["t"], e["kind"], tuple(e["before"]), tuple(e["after"]))
        for e in meta["events"]
    )
    swaps = tuple(
        SwapRecord(w["t"], w["robot"], w["before"], w["after"]) for w in meta.get("swaps", [])
    )
    return cls(
        swaps=swaps,
        scenario=meta["scenario"],
        seed=meta["seed"],
        dt=meta["dt"],
        robot_names=tuple(meta["robot_names"]),
        robot_colours=tuple(meta["robot_colours"]),
        robot_radius=meta["robot_radius"],
        v_max=meta["v_max"],
        w_max=meta["w_max"],
        perimeter_ids=tuple(meta["perimeter_ids"]),
        phase_names=tuple(meta["phase_names"]),
        events=events,
        snapshots=tuple(snaps),
        wall_time=meta["wall_time"],
        robot_models=tuple(meta.get("robot_models", ())),
        idleness=IdlenessLog.from_npz(meta["idleness"], data) if "idleness" in meta else None,
        hazard=data.get("hazard"),
        **{name: data[name] for name in _ARRAYS},
    )


def _check_log(what: str, meta: Mapping[str, Any], data: Mapping[str, np.ndarray]) -> None:
    """Refuse a log whose step, clock or array shapes no run writes (an edited or damaged
    file): every reader of a log (``SimulationResult.load``, ``perimctl mcap``, the
    figures) then meets only what a run records.

    Raises
    ------
    perimctl.CorruptFileError
        ``"<what>: time: nan at step 3 (a run's clock is finite and never goes back)"``,
        ``"<what>: meta.dt: ..."``, ``"<what>: poses: shape ..."``.
    """
    from ..errors import CorruptFileError

    dt = meta.get("dt")
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not dt > 0 or dt == math.inf:
        raise CorruptFileError(what, f"meta.dt: {dt!r} is not a step (a finite number > 0)")
    t = np.asarray(data["time"])
    if t.ndim != 1 or not np.issubdtype(t.dtype, np.number):
        raise CorruptFileError(what, f"time: shape {t.shape} of {t.dtype}, not a 1-D clock")
    bad = ~np.isfinite(t)
    back = np.flatnonzero(np.diff(t) < 0) + 1 if not bad.any() else np.zeros(0, dtype=int)
    if bad.any() or back.size:
        k = int(np.flatnonzero(bad)[0]) if bad.any() else int(back[0])
        raise CorruptFileError(
            what, f"time: {float(t[k])!r} at step {k} (a run's clock is finite and never goes back)"
        )
    T, R = t.size, len(meta.get("robot_names", ()))
    for key, width in (("poses", 3), ("commands", 2), ("references", None), ("errors", None)):
        a = np.asarray(data[key])
        if a.ndim < 2 or a.shape[:2] != (T, R) or (width is not None and a.shape[2:] != (width,)):
            want = f"({T}, {R}{', ' + str(width) if width else ', ...'})"
            raise CorruptFileError(what, f"{key}: shape {a.shape}, not {want} (steps, robots)")
