"""Atomic file output (perimctl._io)."""

from __future__ import annotations

import os
import stat

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from numpy.testing import assert_array_equal

import perimctl as pc
from perimctl._io import (
    atomic_directory,
    atomic_path,
    atomic_write_bytes,
    atomic_write_text,
    check_output_dir,
    probe_folder,
)


class _WriterFailed(RuntimeError):
    pass


def _names(d):
    return sorted(p.name for p in d.iterdir())


@pytest.mark.parametrize("existing", [None, b"old content"])
def test_write_bytes_creates_or_replaces(tmp_path, existing):
    target = tmp_path / "f.bin"
    if existing is not None:
        target.write_bytes(existing)
    assert atomic_write_bytes(target, b"\x00new\xff") == target
    assert target.read_bytes() == b"\x00new\xff"
    assert _names(tmp_path) == ["f.bin"]


@pytest.mark.parametrize("text", ["plain\n", "accents: é ü ∑\r\n", ""])
def test_write_text_round_trips_utf8_and_newlines(tmp_path, text):
    target = atomic_write_text(tmp_path / "t.md", text)
    assert target.read_bytes() == text.encode("utf-8")


def test_failed_write_leaves_the_target_and_no_temp_file(tmp_path, monkeypatch):
    target = tmp_path / "f.txt"
    target.write_text("old")

    def failing_replace(src, dst):
        raise _WriterFailed("disk full")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(_WriterFailed, match="disk full"):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert _names(tmp_path) == ["f.txt"]


def test_failed_encoding_leaves_no_file(tmp_path):
    with pytest.raises(UnicodeEncodeError):
        atomic_write_text(tmp_path / "a.txt", "∑", encoding="ascii")
    assert _names(tmp_path) == []


def test_missing_parent_directory_raises(tmp_path):
    with pytest.raises(FileNotFoundError):
        atomic_write_bytes(tmp_path / "no" / "f.bin", b"x")


@pytest.mark.parametrize("existing", [None, "old"])
def test_path_writer_that_raises_leaves_the_target_untouched(tmp_path, existing):
    target = tmp_path / "fig.png"
    if existing is not None:
        target.write_text(existing)
    with pytest.raises(_WriterFailed, match="half way"):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise _WriterFailed("half way")
    assert _names(tmp_path) == ([] if existing is None else ["fig.png"])
    if existing is not None:
        assert target.read_text() == existing


def test_path_writer_that_deletes_its_file_still_cleans_up(tmp_path):
    with pytest.raises(_WriterFailed):
        with atomic_path(tmp_path / "x.gif") as tmp:
            tmp.unlink()
            raise _WriterFailed("gone")
    assert _names(tmp_path) == []


def test_path_keeps_the_suffix_in_the_same_directory(tmp_path):
    with atomic_path(tmp_path / "log.npz") as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".npz" and tmp.name.startswith(".")
        assert tmp.exists()
        np.savez(tmp, a=np.arange(4.0))
        assert _names(tmp_path) == [tmp.name]  # numpy did not append another ".npz"
    with np.load(tmp_path / "log.npz") as z:
        assert_array_equal(z["a"], np.arange(4.0))
    assert _names(tmp_path) == ["log.npz"]


def test_savefig_through_a_path_gives_the_bytes_of_a_direct_savefig(tmp_path):
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [1, 0])
    meta = {"Software": None}
    fig.savefig(tmp_path / "direct.png", dpi=50, metadata=meta)
    with atomic_path(tmp_path / "atomic.png") as tmp:
        fig.savefig(tmp, dpi=50, metadata=meta)  # format chosen from the kept .png suffix
    plt.close(fig)
    assert (tmp_path / "atomic.png").read_bytes() == (tmp_path / "direct.png").read_bytes()


def test_permissions_are_those_of_a_plain_open(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    want = stat.S_IMODE(plain.stat().st_mode)
    a = atomic_write_text(tmp_path / "a.txt", "x")
    with atomic_path(tmp_path / "b.txt") as tmp:
        tmp.write_text("x")
    assert stat.S_IMODE(a.stat().st_mode) == want
    assert stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == want


def test_data_is_fsynced_before_the_rename(tmp_path, monkeypatch):
    calls = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(
        os, "replace", lambda s, d: (calls.append("replace"), real_replace(s, d))[1]
    )
    atomic_write_bytes(tmp_path / "a", b"1")
    with atomic_path(tmp_path / "b") as tmp:
        tmp.write_bytes(b"2")
    assert calls == ["fsync", "replace", "fsync", "replace"]


# --------------------------------------------------------------------------- result folders

OWNED = ("log.npz", "summary.json")


def test_atomic_directory_creates_then_replaces_the_set_as_a_whole(tmp_path):
    target = tmp_path / "a" / "b" / "run"
    with atomic_directory(target, owned=OWNED) as stage:
        assert stage.parent == target.parent and not target.exists()
        (stage / "log.npz").write_bytes(b"1")
        (stage / "summary.json").write_text("{}")
    assert sorted(p.name for p in target.iterdir()) == ["log.npz", "summary.json"]
    with atomic_directory(target, owned=OWNED) as stage:  # a rerun writes only the log
        (stage / "log.npz").write_bytes(b"2")
    assert sorted(p.name for p in target.iterdir()) == ["log.npz"]  # no stale summary
    assert (target / "log.npz").read_bytes() == b"2"
    assert sorted(p.name for p in target.parent.iterdir()) == ["run"]  # no staging left


def test_atomic_directory_failure_keeps_the_previous_set_and_removes_new_parents(tmp_path):
    old = tmp_path / "run"
    with atomic_directory(old, owned=OWNED) as stage:
        (stage / "log.npz").write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt), atomic_directory(old, owned=OWNED) as stage:
        (stage / "log.npz").write_bytes(b"new, half")
        raise KeyboardInterrupt
    assert (old / "log.npz").read_bytes() == b"old"
    fresh = tmp_path / "x" / "y" / "run"
    with pytest.raises(RuntimeError), atomic_directory(fresh, owned=OWNED):
        raise RuntimeError("the run failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize(
    ("setup", "target", "problem"),
    [
        (lambda d: (d / "f").write_text("x"), "f", "exists and is not a folder"),
        (lambda d: (d / "f").write_text("x"), "f/run", "lies under the file"),
        (lambda d: (d / "f").write_text("x"), "f/a/b", "lies under the file"),
        (
            lambda d: (d / "run").mkdir() or (d / "run" / "notes.txt").write_text("mine"),
            "run",
            r"holds other files \(notes.txt\)",
        ),
    ],
)
def test_bad_output_folders_are_refused_before_anything_is_written(
    setup, target, problem, tmp_path
):
    setup(tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    with pytest.raises(pc.InputError, match=problem):
        check_output_dir(tmp_path / target, owned=OWNED)
    with (
        pytest.raises(pc.InputError, match=problem),
        atomic_directory(tmp_path / target, owned=OWNED),
    ):
        pass
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root may write anywhere"
)
def test_an_unwritable_place_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(pc.InputError, match="cannot write into"):
            check_output_dir(ro / "run", owned=OWNED)
    finally:
        ro.chmod(0o700)


# --------------------------------------------------------------------------- permissions


@pytest.fixture(params=[0o022, 0o077], ids=["umask022", "umask077"])
def umask(request):
    """The process umask set to the parameter for the test (and restored after it)."""
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(p):
    return stat.S_IMODE(os.lstat(p).st_mode)


@pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits")
def test_result_folder_and_files_have_the_modes_of_mkdir_and_open(tmp_path, umask):
    """A result folder (and the parents made for it) is what ``mkdir`` gives under the
    umask, not the 0o700 of a temporary folder; its files what ``open`` gives."""
    (tmp_path / "plain_dir").mkdir()
    (tmp_path / "plain.txt").write_text("x")
    want_dir, want_file = 0o777 & ~umask, 0o666 & ~umask
    assert _mode(tmp_path / "plain_dir") == want_dir  # (no default ACL in the way)
    assert _mode(tmp_path / "plain.txt") == want_file
    target = tmp_path / "new" / "run"
    for content in (b"1", b"2"):  # created, then replaced as a whole
        with atomic_directory(target, owned=("a.bin", "b.txt", "c.npz")) as stage:
            assert _mode(stage) == want_dir
            atomic_write_bytes(stage / "a.bin", content)
            atomic_write_text(stage / "b.txt", "x")
            with atomic_path(stage / "c.npz") as tmp:
                np.savez(tmp, x=np.arange(3))
        assert _mode(target) == want_dir and _mode(target.parent) == want_dir
        assert {p.name: _mode(p) for p in target.iterdir()} == dict.fromkeys(
            ("a.bin", "b.txt", "c.npz"), want_file
        )
    assert _names(tmp_path / "new") == ["run"]


@pytest.mark.skipif(not os.path.isdir("/sys"), reason="needs /sys (Linux)")
def test_a_place_nothing_can_be_made_in_is_refused_even_for_root(tmp_path):
    # os.access answers yes for root on /sys; the check is the operation itself (a hidden
    # folder made and removed), so root's run is refused before any work too
    try:
        os.mkdir("/sys/.perimctl-test")
    except OSError:
        pass
    else:  # pragma: no cover (a writable /sys: nothing to test)
        os.rmdir("/sys/.perimctl-test")
        pytest.skip("/sys is writable here")
    with pytest.raises(pc.InputError, match=r"^--out '/sys/run': cannot write into '/sys': "):
        check_output_dir("/sys/run", owned=OWNED)
    probe_folder(tmp_path, label="--out")  # a writable folder passes and keeps nothing
    assert _names(tmp_path) == []
    with pytest.raises(pc.InputError, match=r"^X: cannot write into '/sys'"):
        probe_folder("/sys", label="X")
