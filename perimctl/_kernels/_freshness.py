"""Keep numba's on-disk cache of the kernels consistent with their sources.

numba stamps a cached kernel with a hash of *its own* source file only. A kernel that calls
a kernel of another module (``team_step`` calls the closest-point search of ``frames``)
keeps its compiled copy of the callee after the callee's file changes, so an edited kernel
module can leave callers running the old code in later processes: results that depend on
which files were edited since the cache was written. perimctl guards against it as a whole:
a digest of every kernel module's source (and numba's version) is stored beside the cache,
and when it no longer matches, the cached kernels of this package are removed before any of
them is loaded, so they are compiled again from the current sources.

The guard covers numba's default location (``__pycache__`` next to the modules) and a
``NUMBA_CACHE_DIR``; other locations (numba's user-wide cache of read-only installs) are
left to numba.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from perimctl._kernels._freshness import purge_stale
>>> d = Path(tempfile.mkdtemp())
>>> _ = (d / "team.team_step-98.py311.nbi").write_bytes(b"old")
>>> purge_stale(d, "digest-1")               # no stamp yet: the cache is of unknown age
1
>>> _ = (d / "team.team_step-98.py311.nbi").write_bytes(b"new")
>>> purge_stale(d, "digest-1")               # same sources: kept
0
>>> purge_stale(d, "digest-2")               # a kernel module changed: removed
1
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from .._io import atomic_write_bytes

__all__ = ["STAMP", "cache_dirs", "purge_stale", "source_digest"]

#: name of the file holding the digest of the sources the cache was compiled from
STAMP = "perimctl-kernels.sha256"

_CACHE_SUFFIXES = (".nbi", ".nbc")


def source_digest(package_dir: Path, version: str) -> str:
    """SHA-256 of every ``*.py`` file of ``package_dir`` (names and bytes) and ``version``."""
    h = hashlib.sha256(version.encode())
    for path in sorted(package_dir.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def cache_dirs(package_dir: Path) -> list[Path]:
    """Where numba keeps the cache of the modules in ``package_dir``.

    ``package_dir/__pycache__`` and, with ``NUMBA_CACHE_DIR`` set, the subfolder numba
    derives from the modules' folder (its name and the SHA-1 of its absolute path).
    """
    dirs = [package_dir / "__pycache__"]
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root:
        folder = os.path.abspath(package_dir)
        sub = os.path.basename(folder) + "_" + hashlib.sha1(folder.encode()).hexdigest()
        dirs.append(Path(os.path.abspath(root)) / sub)
    return dirs


def purge_stale(cache_dir: Path, digest: str) -> int:
    """Remove the numba cache files in ``cache_dir`` unless its stamp equals ``digest``.

    Returns how many files were removed. A missing folder is created and stamped (numba
    then fills it from the current sources); cache files without a stamp are treated as
    stale. The new stamp is written
    atomically once the files are gone. An unwritable folder is skipped (numba then
    caches elsewhere or not at all).
    """
    stamp = cache_dir / STAMP
    try:
        if stamp.read_text().strip() == digest:
            return 0
    except OSError:
        pass
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)  # (stamped before numba's first write)
        files = [p for p in cache_dir.iterdir() if p.suffix in _CACHE_SUFFIXES]
    except OSError:
        return 0
    removed = 0
    try:
        for p in files:
            p.unlink(missing_ok=True)
            removed += 1
        atomic_write_bytes(stamp, digest.encode())
    except OSError:
        pass
    return removed
