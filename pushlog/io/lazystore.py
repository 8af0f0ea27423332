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
from importlib.metadata import version
from pathlib import Path
from typing import Any, cast

from rosbags.interfaces import Nodetype
from rosbags.typesys.store import Typestore

CACHE_DIR = Path(__file__).resolve().parent / "__pycache__"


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
    cache file also carries rosbags' version, so another rosbags builds it again.
    """
    tag = hashlib.sha256(f"{key}|rosbags {version('rosbags')}".encode()).hexdigest()[:16]
    path = CACHE_DIR / f"typestore-{tag}.pickle"
    try:
        definitions = pickle.loads(path.read_bytes())  # noqa: S301 - pushlog's own cache
    except (OSError, pickle.UnpicklingError, EOFError, TypeError, ValueError, AttributeError):
        definitions = None
    if not isinstance(definitions, dict):
        definitions = dict(build().fielddefs)
        _write_cache(path, definitions)
    return LazyTypestore(definitions)


def _write_cache(path: Path, definitions: dict[str, Any]) -> None:
    """Write the cache atomically; where the package is read-only, do without it."""
    tmp: Path | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=".typestore-", suffix=".tmp")
        tmp = Path(name)
        with os.fdopen(fd, "wb") as out:
            pickle.dump(definitions, out, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
    except OSError:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
