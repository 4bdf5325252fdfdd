"""Atomic file output: a file is either its old self or completely written, never half.

Every file perimctl writes (simulation logs, summaries, figures, the report, animations)
goes through this module. The new content is written to a temporary file in the *same
directory* as the target (so the final rename never crosses a file system), flushed and
``fsync``-ed to disk, then moved over the target with :func:`os.replace`, which is atomic on
POSIX and Windows. If anything raises before the rename, the temporary file is removed and
the target is left as it was. The temporary file is created with the permissions a plain
``open(path, "w")`` would give (``0o666`` minus the process umask).

* :func:`atomic_write_bytes`, :func:`atomic_write_text` -- content already in memory;
* :func:`atomic_path` -- a context manager for writers that need a file name (matplotlib's
  ``savefig``, ``numpy.savez``, animation writers): it yields the temporary path, which ends
  with the target's suffix so that writers choosing the format by extension still do.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from perimctl._io import atomic_path, atomic_write_text
>>> with tempfile.TemporaryDirectory() as d:
...     target = atomic_write_text(Path(d) / "a.txt", "first\\n")
...     try:
...         with atomic_path(target) as tmp:
...             _ = tmp.write_text("half")
...             raise RuntimeError("the writer failed")
...     except RuntimeError:
...         pass
...     print(target.read_text().strip(), sorted(p.name for p in Path(d).iterdir()))
first ['a.txt']
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text"]

_ATTEMPTS = 100


def _create_temp(target: Path) -> tuple[int, Path]:
    """Create and open (write-only) a new hidden file next to ``target``; ``(fd, path)``.

    The name is ``.<target name>.<random>.tmp<target suffix>``; ``O_EXCL`` guarantees the
    file is new, and mode ``0o666`` lets the umask set the permissions, as for ``open``.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(_ATTEMPTS):
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp{target.suffix}")
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name next to {str(target)!r}")


def _remove(tmp: Path) -> None:
    try:
        tmp.unlink()
    except FileNotFoundError:
        pass


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; the parent directory must exist.

    Parameters
    ----------
    path : str or os.PathLike
        Target file (created or replaced).
    data : bytes
        The complete new content.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from perimctl._io import atomic_write_bytes
    >>> with tempfile.TemporaryDirectory() as d:
    ...     atomic_write_bytes(Path(d) / "b.bin", b"\\x00\\x01").read_bytes()
    b'\\x00\\x01'
    """
    target = Path(path)
    fd, tmp = _create_temp(target)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (encoded with ``encoding``, newlines as given).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from perimctl._io import atomic_write_text
    >>> with tempfile.TemporaryDirectory() as d:
    ...     atomic_write_text(Path(d) / "t.md", "# title\\n").read_text()
    '# title\\n'
    """
    return atomic_write_bytes(path, text.encode(encoding))


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    For writers that take a file name. The temporary file already exists (empty) when the
    block starts; the writer may overwrite or recreate it. When the block exits normally
    the file is ``fsync``-ed and moved over ``path``; when it raises, ``path`` is untouched
    and the temporary file is deleted.

    Parameters
    ----------
    path : str or os.PathLike
        Target file; its parent directory must exist.

    Yields
    ------
    pathlib.Path
        The temporary file, in the same directory, ending with ``path``'s suffix.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from perimctl._io import atomic_path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with atomic_path(Path(d) / "a.npz") as tmp:
    ...         np.savez(tmp, x=np.arange(3))      # the .npz suffix is kept: no name change
    ...     with np.load(Path(d) / "a.npz") as z:
    ...         print(z["x"], sorted(p.name for p in Path(d).iterdir()))
    [0 1 2] ['a.npz']
    """
    target = Path(path)
    fd, tmp = _create_temp(target)
    os.close(fd)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDWR | getattr(os, "O_BINARY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
        raise
