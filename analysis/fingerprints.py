"""Fingerprints of every built-in scenario: events, assignments, swaps and log hashes.

A refactoring of the simulator must leave every built-in scenario's run the same to the
last bit (or name the change). This script runs each built-in scenario for its first
``--duration`` simulated seconds and prints one JSON object per scenario: the SHA-256 of
the logged poses, commands, references, phases and assignments, the events and the swaps.
Compare two trees by running it under each (``PYTHONPATH=<tree>``) and diffing::

    .venv/bin/python analysis/fingerprints.py --out /tmp/new.json
    PYTHONPATH=/path/to/old/tree .venv/bin/python analysis/fingerprints.py --out /tmp/old.json
    .venv/bin/python analysis/fingerprints.py --compare /tmp/old.json /tmp/new.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np


def fingerprint(name: str, duration: float) -> dict[str, object]:
    """The fingerprint of the first ``duration`` seconds of built-in scenario ``name``."""
    import perimctl as pc

    sc = pc.load_scenario(name)
    res = pc.World.from_scenario(sc).run(duration=min(duration, sc.simulation.duration))

    def digest(a: np.ndarray) -> str:
        return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]

    return {
        "poses": digest(res.poses),
        "commands": digest(res.commands),
        "references": digest(res.references),
        "phase": digest(res.phase),
        "assigned": digest(res.assigned),
        "perimeters": list(res.perimeter_ids),
        "events": [[e.t, e.kind, list(e.before), list(e.after)] for e in res.events],
        "swaps": [[s.t, s.robot, s.before, s.after] for s in res.swaps],
    }


def _write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a temporary file, then a rename)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds (30)")
    ap.add_argument("--only", default="", help="comma-separated scenario names (all)")
    ap.add_argument("--out", type=Path, help="write the JSON here")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("OLD", "NEW"),
                    help="compare two files written with --out and list what differs")
    args = ap.parse_args(argv)
    if args.compare:
        old, new = (json.loads(p.read_text()) for p in args.compare)
        differ = 0
        for name in sorted(set(old) | set(new)):
            a, b = old.get(name), new.get(name)
            if a != b:
                differ += 1
                keys = "missing" if a is None or b is None else ", ".join(
                    k for k in a if a[k] != b.get(k))
                print(f"{name}: differs ({keys})")
        print(f"{differ} of {len(set(old) | set(new))} scenarios differ")
        return 1 if differ else 0
    import perimctl as pc

    names = [n for n in args.only.split(",") if n] or sorted(pc.list_scenarios())
    out = {}
    for name in names:
        out[name] = fingerprint(name, args.duration)
        print(name, out[name]["poses"], file=sys.stderr)
    text = json.dumps(out, indent=1, sort_keys=True)
    if args.out:
        _write(args.out, text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
