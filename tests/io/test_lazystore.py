"""The writers' lazy typestores (pushlog.io.lazystore) against rosbags' full stores: every
type's definition and bytes the same, classes built only when used, the cache kept honest."""

from __future__ import annotations

import pickle
from collections.abc import Callable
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
    held = ("test key", first.definitions)
    assert pickle.loads(cache.read_bytes()) == held  # noqa: S301 - our own file
    again = lazystore.lazy_store("test key", build)
    assert len(builds) == 1
    assert again.definitions == first.definitions
    cache.write_bytes(b"not a pickle")
    lazystore.lazy_store("test key", build)
    assert len(builds) == 2
    assert pickle.loads(cache.read_bytes()) == held  # noqa: S301 - our own file
    cache.write_bytes(pickle.dumps(["a list, not definitions"]))
    lazystore.lazy_store("test key", build)
    assert len(builds) == 3
    cache.write_bytes(pickle.dumps(("a colliding key", {})))  # another key's value
    assert lazystore.lazy_store("test key", build).definitions == first.definitions
    assert len(builds) == 4
    lazystore.lazy_store("another key", build)
    assert len(builds) == 5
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


def _all_functions(store: Typestore, name: str) -> list[bytes | str]:
    """A default ``name`` message through each of rosbags' 12 functions of its Msgdef; where
    one refuses (ROS 1 conversions of a ROS 2 header) its error message."""
    from rosbags.serde import SerdeError

    def run(make: Callable[[], object]) -> bytes | str:
        try:
            return bytes(make())  # type: ignore[call-overload]
        except SerdeError as err:
            return str(err)

    msg = default_message(store, name)
    le = bytes(store.serialize_cdr(msg, name, little_endian=True))
    be = bytes(store.serialize_cdr(msg, name, little_endian=False))
    ros1 = bytes(store.serialize_ros1(msg, name))
    back = [store.deserialize_cdr(le, name), store.deserialize_cdr(be, name)]
    back.append(store.deserialize_ros1(ros1, name))
    return [
        le,
        be,
        ros1,
        *(bytes(store.serialize_ros1(m, name)) for m in back),  # read back, written again
        run(lambda: store.ros1_to_cdr(ros1, name)),
        run(lambda: store.cdr_to_ros1(le, name)),
    ]


@pytest.mark.parametrize(
    "full", [typestores._full_ros2_writer_typestore, typestores._full_ros1_writer_typestore]
)
def test_each_function_made_at_first_use_is_the_one_rosbags_makes(full: object) -> None:
    """The lazy store's message definitions (made at first call) against the full store's
    (all made at once, by rosbags itself): both byte orders of CDR, ROS 1, the conversions
    between them, and deserializing each back, for every type."""
    eager: Typestore = full()  # type: ignore[operator]
    store = lazystore.LazyTypestore(dict(eager.fielddefs))
    for name in sorted(eager.fielddefs):
        assert _all_functions(store, name) == _all_functions(eager, name), name
        ours, theirs = store.get_msgdef(name), eager.get_msgdef(name)
        assert (ours.size_cdr, ours.size_ros1) == (theirs.size_cdr, theirs.size_ros1), name


def test_writing_a_message_makes_only_its_serializer() -> None:
    """Serializing a Twist as CDR makes its little-endian serializer and nothing else of
    the 10 deferred functions (that compiling was 50 ms of a plan file)."""
    store = lazystore.LazyTypestore(dict(typestores._full_ros2_writer_typestore().fielddefs))
    name = "geometry_msgs/msg/Twist"
    store.serialize_cdr(default_message(store, name), name, little_endian=True)
    msgdef = store.get_msgdef(name)
    made = {
        field
        for field in vars(type(msgdef))["__dataclass_fields__"]
        if isinstance(getattr(msgdef, field), lazystore._Deferred)
        and getattr(msgdef, field)._fn is not None
    }
    deferred = [f for f in vars(type(msgdef))["__dataclass_fields__"]
                if isinstance(getattr(msgdef, f), lazystore._Deferred)]  # fmt: skip
    assert len(deferred) == 10
    assert made == {"serialize_cdr_le"}


def test_the_fingerprint_names_the_files_as_they_are(tmp_path: Path) -> None:
    """Another size, another modification time, another file or another place: another
    fingerprint; the same tree: the same one."""
    import os

    (tmp_path / "pkg").mkdir()
    mod = tmp_path / "pkg" / "mod.py"
    mod.write_text("x = 1\n")
    (tmp_path / "notes.txt").write_text("not Python")
    first = lazystore.tree_fingerprint(tmp_path)
    assert lazystore.tree_fingerprint(tmp_path) == first
    (tmp_path / "notes.txt").write_text("still not Python, longer")
    assert lazystore.tree_fingerprint(tmp_path) == first
    st = mod.stat()
    os.utime(mod, ns=(st.st_atime_ns, st.st_mtime_ns + 1))
    touched = lazystore.tree_fingerprint(tmp_path)
    assert touched != first
    mod.write_text("x = 22\n")
    os.utime(mod, ns=(st.st_atime_ns, st.st_mtime_ns + 1))
    assert lazystore.tree_fingerprint(tmp_path) not in {first, touched}
    (tmp_path / "pkg" / "new.py").write_text("")
    assert lazystore.tree_fingerprint(tmp_path / "pkg") != lazystore.tree_fingerprint(tmp_path)
    assert len(lazystore.rosbags_fingerprint()) == 16
