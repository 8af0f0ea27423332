"""The writers' lazy typestores (pushlog.io.lazystore) against rosbags' full stores: every
type's definition and bytes the same, classes built only when used, the cache kept honest."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
from rosbags.typesys.store import Typestore

from pushlog.io import lazystore, typestores
from pushlog.io.messages import default_message


@pytest.mark.parametrize(
    ("lazy", "full", "ros_version"),
    [
        (typestores.ros2_writer_typestore, typestores._full_ros2_writer_typestore, 2),
        (typestores.ros1_writer_typestore, typestores._full_ros1_writer_typestore, 1),
    ],
)
def test_every_type_is_defined_and_serialized_as_in_the_full_store(
    lazy: object, full: object, ros_version: int
) -> None:
    """Each of the full store's types (ROS 2 Humble's or ROS 1 Noetic's, and pushlog's):
    the same message definition text and hash a schema carries, and a default message of
    it serialized to the same bytes, built in either store."""
    eager: Typestore = full()  # type: ignore[operator]
    store: Typestore = lazy()  # type: ignore[operator]
    assert isinstance(store, lazystore.LazyTypestore)
    names = sorted(eager.fielddefs)
    assert len(names) > 150
    for name in names:
        assert name in store.types and name in store.fielddefs, name
        assert store.generate_msgdef(name, ros_version=ros_version) == eager.generate_msgdef(
            name, ros_version=ros_version
        ), name
        ours, theirs = default_message(store, name), default_message(eager, name)
        if ros_version == 2:
            assert bytes(store.serialize_cdr(ours, name)) == bytes(
                eager.serialize_cdr(theirs, name)
            ), name
        else:
            assert bytes(store.serialize_ros1(ours, name)) == bytes(
                eager.serialize_ros1(theirs, name)
            ), name
    assert "no_msgs/msg/Nothing" not in store.types
    with pytest.raises(KeyError):
        store.types["no_msgs/msg/Nothing"]


def test_a_type_is_built_with_what_it_embeds_and_nothing_else() -> None:
    """Looking up PoseStamped registers it, its Header, Time, Pose, Point and Quaternion:
    the cost of a store is the types a command uses."""
    store = lazystore.LazyTypestore(dict(typestores._full_ros2_writer_typestore().fielddefs))
    assert dict.__len__(store.types) == 0
    store.types["geometry_msgs/msg/PoseStamped"]
    assert sorted(dict.keys(store.types)) == [
        "builtin_interfaces/msg/Time",
        "geometry_msgs/msg/Point",
        "geometry_msgs/msg/Pose",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/Quaternion",
        "std_msgs/msg/Header",
    ]


def test_the_cache_is_built_when_missing_or_damaged_and_per_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No cache: the full store is built once and its definitions written; the next store
    reads them; a damaged file is rebuilt, never trusted; another key is another file."""
    monkeypatch.setattr(lazystore, "CACHE_DIR", tmp_path)
    builds: list[int] = []

    def build() -> Typestore:
        builds.append(1)
        return typestores._full_ros2_writer_typestore()

    first = lazystore.lazy_store("test key", build)
    (cache,) = tmp_path.glob("typestore-*.pickle")
    assert len(builds) == 1
    assert pickle.loads(cache.read_bytes()) == first.definitions  # noqa: S301 - our own file
    again = lazystore.lazy_store("test key", build)
    assert len(builds) == 1
    assert again.definitions == first.definitions
    cache.write_bytes(b"not a pickle")
    lazystore.lazy_store("test key", build)
    assert len(builds) == 2
    assert pickle.loads(cache.read_bytes()) == first.definitions  # noqa: S301 - our own file
    cache.write_bytes(pickle.dumps(["a list, not definitions"]))
    lazystore.lazy_store("test key", build)
    assert len(builds) == 3
    lazystore.lazy_store("another key", build)
    assert len(builds) == 4
    assert len(list(tmp_path.glob("typestore-*.pickle"))) == 2
    assert not list(tmp_path.glob(".typestore-*"))  # no temporary file left


def test_a_read_only_cache_directory_leaves_the_store_working(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Where the cache cannot be written (a read-only install) the store is still built."""
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache directory would be")
    monkeypatch.setattr(lazystore, "CACHE_DIR", blocked)
    store = lazystore.lazy_store("read-only", typestores._full_ros2_writer_typestore)
    msg = default_message(store, "geometry_msgs/msg/Twist")
    assert len(bytes(store.serialize_cdr(msg, "geometry_msgs/msg/Twist"))) == 52
