"""Atomic file output: a file is either its old self or completely written, never half.

Every file perimctl writes (simulation logs, summaries, figures, the report, animations)
goes through this module. The new content is written to a temporary file in the *same
directory* as the target (so the final rename never crosses a file system), flushed and
``fsync``-ed to disk, then moved over the target with :func:`os.replace`, which is atomic on
POSIX and Windows. If anything raises before the rename, the temporary file is removed and
the target is left as it was. The temporary file is created with the permissions a plain
``open(path, "w")`` would give (``0o666`` minus the process umask), and a staging folder
with those of a plain ``mkdir`` (``0o777`` minus the umask): both are created with the
full mode and the kernel applies the umask (and a default ACL of the parent folder, if
any) at creation, so the umask is never read or changed here (:func:`os.umask` can only
read it by setting it, for the whole process, which races with other threads).

* :func:`atomic_write_bytes`, :func:`atomic_write_text` -- content already in memory;
* :func:`atomic_path` -- a context manager for writers that need a file name (matplotlib's
  ``savefig``, ``numpy.savez``, animation writers): it yields the temporary path, which ends
  with the target's suffix so that writers choosing the format by extension still do;
* :func:`atomic_directory` -- a *set* of files (a simulation's log, summary and figure)
  written into a hidden staging folder beside the target folder and renamed into place
  as a whole, so the folder holds the previous complete set or the new one, never a mix;
  :func:`check_output_dir` is its check of the target, for use before any work;
* :func:`check_output_file` -- the check of a single target file (an MCAP recording), for
  use before any work, as :func:`check_output_dir` is for a folder.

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
import shutil
import signal
import threading
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

__all__ = [
    "atomic_directory",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "probe_folder",
]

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


def _create_stage(target: Path) -> Path:
    """Create a new empty hidden folder next to ``target``; its path.

    The name is ``.<target name>.<random>.tmp``. Mode ``0o777`` lets the umask set the
    permissions, as for a plain ``mkdir`` (:func:`tempfile.mkdtemp` would give ``0o700``,
    which the rename would carry over to the result folder).
    """
    for _ in range(_ATTEMPTS):
        stage = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
        try:
            os.mkdir(stage, 0o777)
        except FileExistsError:
            continue
        return stage
    raise FileExistsError(f"no free staging folder name next to {str(target)!r}")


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


# --------------------------------------------------------------------------- result folders


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold back SIGINT (Ctrl-C) during a few renames; it is delivered right after."""
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = mask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # e.g. Windows: directories cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _problem(err: OSError) -> str:
    return (err.strerror or str(err)).lower()


def probe_folder(folder: str | os.PathLike[str], *, label: str) -> None:
    """Check that files and folders can be made in the existing folder ``folder``.

    A hidden folder is created there and removed at once: :func:`os.access` answers yes
    for ``root`` even where nothing can be made (a read-only file system, a kernel folder
    such as ``/sys``), so the test is the operation itself.

    Raises
    ------
    InputError
        ``"<label>: cannot write into 'd': permission denied"`` (the system's reason).

    Examples
    --------
    >>> from perimctl._io import probe_folder
    >>> try:
    ...     probe_folder("/proc", label="--out")
    ... except InputError as err:
    ...     print(err.field)
    --out
    """
    where = Path(folder)
    try:
        stage = _create_stage(where / ".perimctl-probe")
    except OSError as err:
        raise InputError(label, f"cannot write into {str(where)!r}: {_problem(err)}") from None
    os.rmdir(stage)


def check_output_dir(path: str | os.PathLike[str], *, owned: Collection[str]) -> Path:
    """Check that ``path`` can become a result folder holding the files ``owned``.

    Nothing is left behind (:func:`probe_folder` makes and removes a hidden folder where
    the staging folder will be). ``path`` is fine when it does not exist yet (its parents
    are created later) or is a folder holding nothing but ``owned`` files (a previous
    run's output, replaced as a whole).

    Raises
    ------
    InputError
        ``"--out 'x': exists and is not a folder"``, ``"... lies under the file 'a'"``,
        ``"... holds other files (notes.txt): ..."``, ``"... cannot write into '/'"``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from perimctl._io import check_output_dir
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "f").write_text("x")
    ...     try:
    ...         check_output_dir(Path(d) / "f" / "run", owned=["log.npz"])
    ...     except InputError as err:
    ...         print(err.problem.replace(d, "D"))
    lies under the file 'D/f', not in a folder
    """
    target = Path(path)
    label = f"--out {str(path)!r}"
    if target.exists() or target.is_symlink():
        if not target.is_dir():
            raise InputError(label, "exists and is not a folder")
        try:
            others = sorted(p.name for p in target.iterdir() if p.name not in set(owned))
        except OSError as err:
            raise InputError(label, f"cannot list the folder: {_problem(err)}") from None
        if others:
            shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
            raise InputError(
                label,
                f"holds other files ({shown}); the result set replaces the folder as a "
                "whole: give a new or empty folder, or a previous run's output",
            )
    parent = target.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(label, f"lies under the file {str(parent)!r}, not in a folder")
    probe_folder(parent, label=label)
    return target


def check_output_file(path: str | os.PathLike[str], *, label: str) -> Path:
    """Check that ``path`` can be written as a file by :func:`atomic_path`, before any work.

    ``path`` is fine when it does not exist yet or is a regular file (replaced), and its
    directory exists and can be written: a hidden temporary file is created there and
    removed again at once (the test :func:`atomic_path` relies on; it also finds a
    read-only file system and a folder that even ``root`` cannot write).

    Parameters
    ----------
    path : str or os.PathLike
        The target file.
    label : str
        The option or argument that named it (``"--mcap"``, ``"OUT"``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        ``"<label>: 'x' is a folder, not a file"``, ``"... directory 'd' does not exist"``,
        ``"... lies under the file 'a', not in a folder"``,
        ``"... cannot write into 'd': permission denied"``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from perimctl._io import check_output_file
    >>> with tempfile.TemporaryDirectory() as d:
    ...     try:
    ...         check_output_file(d, label="--mcap")
    ...     except InputError as err:
    ...         print(err.problem.replace(d, "D"), sorted(Path(d).iterdir()))
    'D' is a folder, not a file []
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(label, f"{str(path)!r} is a folder, not a file")
    if target.exists() and not target.is_file():
        raise InputError(label, f"{str(path)!r} exists and is not a regular file")
    parent = target.parent
    if not parent.is_dir():
        up = parent.absolute()
        while not up.exists():
            up = up.parent
        if up.is_dir():
            raise InputError(label, f"directory {str(parent)!r} does not exist")
        raise InputError(label, f"{str(path)!r} lies under the file {str(up)!r}, not in a folder")
    try:
        fd, probe = _create_temp(target)
    except OSError as err:
        raise InputError(label, f"cannot write into {str(parent)!r}: {_problem(err)}") from None
    os.close(fd)
    _remove(probe)
    return target


@contextmanager
def atomic_directory(path: str | os.PathLike[str], *, owned: Collection[str]) -> Iterator[Path]:
    """A folder of results that appears (or replaces the previous one) as a whole.

    On entry ``path`` is checked (:func:`check_output_dir`), its missing parents are
    created and an empty hidden staging folder is made beside it (this is where an
    unwritable place is found, before any work). The block writes the files ``owned``
    into the yielded folder. On normal exit the files are ``fsync``-ed and the staging
    folder is renamed to ``path``; a previous folder at ``path`` is first renamed
    aside and deleted afterwards, with Ctrl-C held back between the two renames. If the
    block raises (also ``KeyboardInterrupt``), the staging folder and the parents
    created on entry are removed and ``path`` is untouched. So ``path`` always holds
    either the previous complete set or the new complete set, never a mix. The folder
    and its missing parents get the permissions of a plain ``mkdir`` under the current
    umask; the files those of the writers (a plain ``open`` for the atomic writers here).

    Parameters
    ----------
    path : str or os.PathLike
        The result folder.
    owned : collection of str
        The names of the files of a result set (an existing folder may hold only these).

    Yields
    ------
    pathlib.Path
        The staging folder (same file system as ``path``).

    Raises
    ------
    InputError
        ``path`` cannot be a result folder (see :func:`check_output_dir`), or its
        parent cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from perimctl._io import atomic_directory
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with atomic_directory(Path(d) / "run", owned=["a.txt"]) as stage:
    ...         _ = (stage / "a.txt").write_text("new")
    ...     try:
    ...         with atomic_directory(Path(d) / "run", owned=["a.txt"]) as stage:
    ...             _ = (stage / "a.txt").write_text("newer, half")
    ...             raise KeyboardInterrupt
    ...     except KeyboardInterrupt:
    ...         pass
    ...     print(sorted(p.name for p in Path(d).iterdir()), (Path(d) / "run/a.txt").read_text())
    ['run'] new
    """
    target = check_output_dir(path, owned=owned).absolute()
    label = f"--out {str(path)!r}"
    created: Path | None = None  # the topmost parent made here (removed again on failure)
    missing = [p for p in target.parents if not p.exists()]
    try:
        if missing:
            created = missing[-1]
            target.parent.mkdir(parents=True, exist_ok=True)
        stage = _create_stage(target)
    except OSError as err:
        if created is not None:
            shutil.rmtree(created, ignore_errors=True)
        raise InputError(label, f"cannot create the folder: {_problem(err)}") from None
    try:
        yield stage
        for p in stage.iterdir():
            fd = os.open(p, os.O_RDONLY | getattr(os, "O_BINARY", 0))
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        _fsync_dir(stage)
        with _sigint_deferred():
            _swap_in(stage, target)
    except BaseException:
        with _sigint_deferred():
            shutil.rmtree(stage, ignore_errors=True)
            if created is not None:
                shutil.rmtree(created, ignore_errors=True)
        raise


def _swap_in(stage: Path, target: Path) -> None:
    """Rename ``stage`` to ``target``, moving a previous ``target`` aside and deleting it."""
    old: Path | None = None
    if target.exists():
        old = target.with_name(f".{target.name}.{secrets.token_hex(4)}.old")
        os.replace(target, old)
    try:
        os.replace(stage, target)
    except BaseException:
        if old is not None:
            os.replace(old, target)
        raise
    _fsync_dir(target.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
