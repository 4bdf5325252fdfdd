"""The guard that keeps numba's cache of the kernels consistent with their sources."""

from __future__ import annotations

from pathlib import Path

import numba
import numba.core.caching
import pytest

import perimctl._kernels as kernels
from perimctl._kernels._freshness import STAMP, cache_dirs, purge_stale, source_digest


def _fill(folder: Path, names=("a.f-1.py311.nbi", "a.f-1.py311.1.nbc", "b.g-9.py311.nbi")):
    folder.mkdir(parents=True, exist_ok=True)
    for n in names:
        (folder / n).write_bytes(b"compiled")
    (folder / "other.cpython-311.pyc").write_bytes(b"bytecode")


def test_unstamped_cache_is_removed_and_stamped(tmp_path):
    _fill(tmp_path)
    assert purge_stale(tmp_path, "d1") == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.cpython-311.pyc", STAMP]
    assert (tmp_path / STAMP).read_text() == "d1"


def test_cache_of_the_same_sources_is_kept(tmp_path):
    purge_stale(tmp_path, "d1")
    _fill(tmp_path)
    assert purge_stale(tmp_path, "d1") == 0
    assert len(list(tmp_path.glob("*.nb?"))) == 3


def test_cache_of_other_sources_is_removed(tmp_path):
    purge_stale(tmp_path, "d1")
    _fill(tmp_path)
    assert purge_stale(tmp_path, "d2") == 3
    assert not list(tmp_path.glob("*.nb?"))
    assert (tmp_path / STAMP).read_text() == "d2"


def test_missing_folder_is_created_stamped(tmp_path):
    folder = tmp_path / "x" / "__pycache__"
    assert purge_stale(folder, "d1") == 0
    assert (folder / STAMP).read_text() == "d1"


@pytest.mark.parametrize("edit", ["change", "add", "rename"])
def test_digest_follows_every_source_file(tmp_path, edit):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    before = source_digest(tmp_path, "0.1")
    if edit == "change":
        (tmp_path / "b.py").write_text("y = 3\n")
    elif edit == "add":
        (tmp_path / "c.py").write_text("")
    else:
        (tmp_path / "b.py").rename(tmp_path / "bb.py")
    assert source_digest(tmp_path, "0.1") != before
    assert source_digest(tmp_path, "0.2") != source_digest(tmp_path, "0.1")


def test_numba_cache_dir_is_where_numba_puts_it(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    here = Path(kernels.__file__).parent
    dirs = cache_dirs(here)
    # numba's own rule for the subfolder of a source file under NUMBA_CACHE_DIR
    sub = numba.core.caching._CacheLocator.get_suitable_cache_subpath(str(here / "team.py"))
    assert dirs == [here / "__pycache__", tmp_path / sub]


def test_importing_the_kernels_stamped_their_cache():
    here = Path(kernels.__file__).parent
    stamp = here / "__pycache__" / STAMP
    assert stamp.read_text() == source_digest(here, numba.__version__)
