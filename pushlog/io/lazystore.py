"""A rosbags typestore that builds each message class when it is first used.

rosbags' ROS 2 Humble store is a chain of modules (Dashing, Eloquent, Foxy, Galactic,
Humble) that define all their 243 message classes when imported: 0.08 s of CPU time for a
command that writes a plan file with a dozen types. :class:`LazyTypestore` holds the
store's definitions (rosbags' own ``fielddefs``, unchanged) and registers a type, with the
types it embeds, at its first lookup, through rosbags' own :meth:`Typestore.register`, so
its classes, serializers and definitions are rosbags' as they would be in the full store.

The definitions are read from a cache next to this module's bytecode, one per store and
rosbags version; where it is missing or unreadable they are taken from the full store,
built once, and the cache is written again (atomically; a read-only install just skips it).
rosbags has no lazy store of its own (0.11: ``get_typestore`` imports the whole module).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, TypeVar, cast

import rosbags.typesys.stores
from rosbags.interfaces import Msgdef, Nodetype
from rosbags.serde.cdr import generate_deserialize_cdr, generate_getsize_cdr, generate_serialize_cdr
from rosbags.serde.ros1 import (
    generate_cdr_to_ros1,
    generate_deserialize_ros1,
    generate_getsize_ros1,
    generate_ros1_to_cdr,
    generate_serialize_ros1,
)
from rosbags.typesys.base import normalize_fieldname
from rosbags.typesys.store import Typestore

CACHE_DIR = Path(__file__).resolve().parent / "__pycache__"

T = TypeVar("T")


class _Lazy(dict[str, Any]):
    """A dict of a store's types or definitions that registers a missing known type.

    ``d[name]`` registers; ``d.get(name)`` does not (rosbags' ``register`` asks it whether
    a type is registered yet).
    """

    def __init__(self, store: LazyTypestore) -> None:
        super().__init__()
        self._store = store

    def __missing__(self, name: str) -> Any:  # noqa: ANN401 - a class or a definition
        self._store.load(name)
        if not dict.__contains__(self, name):
            raise KeyError(name)  # not a type of this store: rosbags' own error
        return dict.__getitem__(self, name)

    def __contains__(self, name: object) -> bool:
        return dict.__contains__(self, name) or name in self._store.definitions


class LazyTypestore(Typestore):
    """A :class:`Typestore` over ``definitions`` that registers each type at first use.

    ``store.types[name]``, ``store.fielddefs[name]``, ``name in store.types`` and every
    rosbags method that looks a type up behave as in the full store; iterating ``types``
    or ``fielddefs`` lists only the types registered so far.
    """

    def __init__(self, definitions: dict[str, Any]) -> None:
        """Hold ``definitions`` (rosbags' ``fielddefs`` of a store); register none yet."""
        super().__init__()
        self.definitions = definitions
        self.types = cast("Any", _Lazy(self))
        self.fielddefs = cast("Any", _Lazy(self))

    def load(self, name: str) -> None:
        """Register ``name`` and the types it embeds that are not registered yet."""
        todo, found = [name], {}
        while todo:
            typ = todo.pop()
            if typ in found or dict.__contains__(self.fielddefs, typ):
                continue
            if typ not in self.definitions:
                continue  # unknown here: the lookup raises rosbags' KeyError
            found[typ] = self.definitions[typ]
            todo.extend(_embedded(self.definitions[typ][1]))
        if found:
            self.register(found)

    def get_msgdef(self, typename: str) -> Msgdef[object]:
        """Return rosbags' message definition of ``typename``, its functions made at first use.

        rosbags' :meth:`Typestore.get_msgdef` generates and compiles all 12 (de)serializers
        of a type at once: CDR in both byte orders, ROS 1, and the conversions between them.
        A plan file uses 2 of them per type, and compiling the rest was 50 ms of ``pushlog
        plan``. The same rosbags generators make each one here, the first time it is called.
        The sizes are needed as numbers up front, so the two size functions are made now.
        """
        if typename not in self.cache:
            fields = [(normalize_fieldname(n), d) for n, d in self.fielddefs[typename][1]]
            getsize_cdr, size_cdr = generate_getsize_cdr(fields, self)
            getsize_ros1, size_ros1 = generate_getsize_ros1(fields, self)

            def later(make: Callable[[], Any]) -> Any:  # noqa: ANN401 - one of rosbags' types
                return _Deferred(make)

            self.cache[typename] = Msgdef(
                typename,
                fields,
                self.types[typename],
                size_cdr,
                getsize_cdr,
                later(lambda: generate_serialize_cdr(fields, self, "le")),
                later(lambda: generate_serialize_cdr(fields, self, "be")),
                later(lambda: generate_deserialize_cdr(fields, self, "le")),
                later(lambda: generate_deserialize_cdr(fields, self, "be")),
                size_ros1,
                getsize_ros1,
                later(lambda: generate_serialize_ros1(fields, self)),
                later(lambda: generate_deserialize_ros1(fields, self)),
                later(lambda: generate_ros1_to_cdr(fields, typename, self, copy=False)),
                later(lambda: generate_ros1_to_cdr(fields, typename, self, copy=True)),
                later(lambda: generate_cdr_to_ros1(fields, typename, self, copy=False)),
                later(lambda: generate_cdr_to_ros1(fields, typename, self, copy=True)),
            )
        return self.cache[typename]


class _Deferred:
    """A function made by ``make()`` at its first call, then called directly."""

    __slots__ = ("_fn", "_make")

    def __init__(self, make: Callable[[], Callable[..., Any]]) -> None:
        self._make = make
        self._fn: Callable[..., Any] | None = None

    def __call__(self, *args: Any) -> Any:  # noqa: ANN401 - rosbags' signatures
        fn = self._fn
        if fn is None:  # two threads may both make it: the same function either way
            fn = self._fn = self._make()
        return fn(*args)


def _embedded(fields: list[tuple[str, Any]]) -> list[str]:
    """The message type names a definition's fields embed (arrays and sequences too)."""
    out = []
    for _, field in fields:
        node = field
        while node[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            node = node[1][0]
        if node[0] == Nodetype.NAME:
            out.append(str(node[1]))
    return out


def lazy_store(key: str, build: Callable[[], Typestore]) -> LazyTypestore:
    """Return a lazy store of the definitions ``build()`` registers, cached under ``key``.

    ``key`` names what ``build`` makes (the store and the texts of the types it adds); the
    cache also carries the installed rosbags' fingerprint, so another rosbags builds it again.
    """
    definitions = cached("typestore", key, lambda: dict(build().fielddefs))
    return LazyTypestore(definitions)


def cached(kind: str, key: str, build: Callable[[], T]) -> T:
    """Return what ``build()`` returns, from a pickle cached under ``kind`` and ``key``.

    For values rosbags derives from its own definitions (a store's definitions, a QoS text).
    The cache file's name hashes ``key`` and rosbags' fingerprint; the file holds ``key``
    too. A missing, unreadable or foreign cache is built again and written again.
    """
    tag = hashlib.sha256(f"{key}|rosbags {rosbags_fingerprint()}".encode()).hexdigest()[:16]
    path = CACHE_DIR / f"{kind}-{tag}.pickle"
    try:
        held = pickle.loads(path.read_bytes())  # noqa: S301 - pushlog's own cache
    except (OSError, pickle.UnpicklingError, EOFError, TypeError, ValueError, AttributeError):
        held = None
    if isinstance(held, tuple) and len(held) == 2 and held[0] == key:
        return cast("T", held[1])
    value = build()
    _write_cache(path, (key, value))
    return value


@cache
def rosbags_fingerprint() -> str:
    """Name the installed rosbags by its modules' paths, sizes and modification times.

    Not by its version from importlib.metadata, whose import alone costs 35 ms of start-up.
    An upgrade, a reinstall or an edited module of rosbags changes the fingerprint.
    """
    return tree_fingerprint(Path(rosbags.typesys.stores.__file__).resolve().parents[2])


def tree_fingerprint(root: Path) -> str:
    """Hash ``root`` and the path, size and modification time of every ``.py`` file under it."""
    parts = [root.as_posix()]
    for path in sorted(root.glob("**/*.py")):
        st = path.stat()
        parts.append(f"{path.relative_to(root).as_posix()}:{st.st_size}:{st.st_mtime_ns}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def _write_cache(path: Path, held: tuple[str, object]) -> None:
    """Write the cache atomically; where the package is read-only, do without it."""
    tmp: Path | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=".tmp")
        tmp = Path(name)
        with os.fdopen(fd, "wb") as out:
            pickle.dump(held, out, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
    except OSError:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
