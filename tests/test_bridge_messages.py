"""The bridge's IDL messages serialise to the CDR bytes of an independent ROS 2 serialiser.

The reference is the ``rosbags`` type store of ROS 2 Humble and Jazzy: every message the
bridge uses, filled with distinct non-trivial values (strings of odd length and empty
sequences included, to exercise the alignment rules), must give the same bytes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("cyclonedds")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from perimctl.bridge import messages as m  # noqa: E402

STORES = [rosbags_typesys.Stores.ROS2_HUMBLE, rosbags_typesys.Stores.ROS2_JAZZY]


@pytest.fixture(scope="module")
def stores():
    """The rosbags type stores (built once: each takes a while to parse)."""
    return {s: rosbags_typesys.get_typestore(s) for s in STORES}


def _ours(ros_name: str, rng: np.random.Generator, depth: int = 0):
    """A message of ours with deterministic pseudo-random field values."""
    cls = m.ROS_MESSAGES[ros_name]
    kw = {}
    for f in dataclasses.fields(cls):
        kw[f.name] = _value(cls, f, rng, depth)
    return cls(**kw)


def _value(cls, f, rng, depth):
    t = str(cls.__annotations__[f.name])
    default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
    if "sequence" in t and "uint8" in t:
        return [int(b) for b in rng.integers(0, 256, size=int(rng.integers(0, 6)))]
    if "array" in t:
        return [float(x) for x in rng.normal(size=36)]
    if "sequence" in t:
        sub = _elem(t)
        n = int(rng.integers(0, 4)) if depth < 2 else 0
        return [_ours(sub, rng, depth + 1) for _ in range(n)]
    if isinstance(default, bool):
        return bool(rng.integers(0, 2))
    if isinstance(default, str):
        return "abcdefg"[: int(rng.integers(0, 8))]
    if "float32" in t:
        return float(np.float32(rng.normal()))
    if "float64" in t:
        return float(rng.normal())
    if "uint32" in t:
        return int(rng.integers(0, 2**32))
    if "int32" in t:
        return int(rng.integers(-(2**31), 2**31))
    name = next(k for k, v in m.ROS_MESSAGES.items() if v is type(default))
    return _ours(name, rng, depth + 1)


def _elem(t: str) -> str:
    for name, cls in m.ROS_MESSAGES.items():
        if cls.__name__ in t.split("[")[-1]:
            return name
    raise AssertionError(t)


def _theirs(store, ros_name: str, msg):
    """The same content as a rosbags message object of ``store``."""
    cls = store.types[ros_name]
    kw = {}
    for f in dataclasses.fields(cls):
        if f.name == "__msgtype__" or "ClassVar" in str(f.type):
            continue
        v = getattr(msg, f.name)
        if isinstance(v, list) and v and isinstance(v[0], int):
            v = np.array(v, dtype=np.uint8)
        elif isinstance(v, list) and (not v or isinstance(v[0], float)):
            ftype = str(f.type)
            if "ndarray" in ftype:
                v = np.array(v, dtype=np.uint8 if "uint8" in ftype else np.float64)
            elif not v:
                v = []
        if isinstance(v, list) and v and dataclasses.is_dataclass(v[0]):
            sub = next(k for k, c in m.ROS_MESSAGES.items() if c is type(v[0]))
            v = [_theirs(store, sub, x) for x in v]
        elif dataclasses.is_dataclass(v):
            sub = next(k for k, c in m.ROS_MESSAGES.items() if c is type(v))
            v = _theirs(store, sub, v)
        kw[f.name] = v
    return cls(**kw)


@pytest.mark.parametrize("store_name", STORES, ids=lambda s: s.name)
@pytest.mark.parametrize("ros_name", sorted(m.ROS_MESSAGES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cdr_bytes_equal_rosbags(stores, store_name, ros_name, seed):
    store = stores[store_name]
    ours = _ours(ros_name, np.random.default_rng([seed, len(ros_name)]))
    theirs = _theirs(store, ros_name, ours)
    want = bytes(store.serialize_cdr(theirs, ros_name))
    got = bytes(ours.serialize())
    assert got == want, (ros_name, got.hex(), want.hex())
    # and back: rosbags reads what we wrote
    back = store.deserialize_cdr(got, ros_name)
    assert bytes(store.serialize_cdr(back, ros_name)) == want


@pytest.mark.parametrize("ros_name", sorted(m.ROS_MESSAGES))
def test_dds_type_names_follow_ros2(ros_name):
    pkg, kind, name = ros_name.split("/")
    assert m.dds_type_name(m.ROS_MESSAGES[ros_name]) == f"{pkg}::{kind}::dds_::{name}_"


def test_every_field_matches_the_ros_definition(stores):
    """Same field names in the same order as both distributions (a missing field would
    shift every byte after it, but an all-default message could still match)."""
    for store in stores.values():
        for ros_name, cls in m.ROS_MESSAGES.items():
            theirs = [
                f.name
                for f in dataclasses.fields(store.types[ros_name])
                if f.name != "__msgtype__" and "ClassVar" not in str(f.type)
            ]
            assert [f.name for f in dataclasses.fields(cls)] == theirs, ros_name


@pytest.mark.parametrize(
    ("ros", "dds"), [("/red/odom", "rt/red/odom"), ("perimeters/leak", "rt/perimeters/leak")]
)
def test_topic_prefix(ros, dds):
    assert m.ros_topic(ros) == dds
