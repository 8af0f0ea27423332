"""Limits on what a file may make pushlog allocate or compute, and the one YAML reader.

A scene, map, topic map, pipeline or suite of a few kilobytes must not ask for gigabytes or
hours: every file pushlog reads goes through :func:`load_yaml` (a size cap, YAML alias
expansion and nesting counted on the parsed node graph before anything is built from it), and
the builders check their own limits (raster cells, image pixels, obstacles) before they
allocate. A limit exceeded is a one-line error naming the limit and the environment variable
that raises it, e.g. ``PUSHLOG_MAX_MAP_CELLS=100000000 pushlog plan ...``.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Final

import yaml

from pushlog.errors import ConfigError


@dataclass(frozen=True, slots=True)
class Limit:
    """A bound with its default and the environment variable that overrides it."""

    name: str  # what is bounded, in messages
    env: str
    default: int

    @property
    def value(self) -> int:
        """Return the bound in force (the environment's, else the default)."""
        raw = os.environ.get(self.env)
        if raw is None:
            return self.default
        try:
            v = int(float(raw))
        except (ValueError, OverflowError) as err:
            raise ConfigError(
                self.env,
                f"must be a positive integer, got {raw!r}",
                f"unset it or set {self.env}=N",
            ) from err
        if v < 1:
            raise ConfigError(
                self.env,
                f"must be a positive integer, got {raw!r}",
                f"unset it or set {self.env}=N",
            )
        return v

    def check(self, path: Path | str, amount: float, what: str) -> None:
        """Fail if ``amount`` exceeds the bound.

        Raises:
            ConfigError: naming the file, the amount, the limit and how to raise it.
        """
        bound = self.value
        if not amount <= bound:  # also catches NaN
            size = f"is {amount:.4g}" if math.isfinite(amount) else "is larger"
            raise ConfigError(
                path,
                f"{what} {size}, more than the limit of {bound} {self.name}",
                f"check the file, or raise the limit with {self.env}={_suggest(amount, bound)}",
            )


def _suggest(amount: float, bound: int) -> int:
    if not math.isfinite(amount):
        return bound * 10
    return max(bound * 2, int(amount) + 1)


FILE_BYTES: Final = Limit("bytes", "PUSHLOG_MAX_FILE_BYTES", 16 << 20)
YAML_NODES: Final = Limit("YAML values (aliases expanded)", "PUSHLOG_MAX_YAML_NODES", 1_000_000)
YAML_DEPTH: Final = Limit("levels of YAML nesting", "PUSHLOG_MAX_YAML_DEPTH", 64)
# ~40 bytes a cell over a world's arrays: 16M cells (80 m × 80 m at 2 cm) stay under 1 GB
MAP_CELLS: Final = Limit("map cells", "PUSHLOG_MAX_MAP_CELLS", 16_000_000)
OBSTACLES: Final = Limit("obstacles", "PUSHLOG_MAX_OBSTACLES", 10_000)
# a chunk of a log, decompressed: rosbag2 and Foxglove write ~1 MB chunks, a chunk holding
# one large point cloud or image a few ten MB; a claim beyond this is refused before it is
# inflated (a 100 kB file must not ask for a terabyte)
CHUNK_BYTES: Final = Limit("bytes of a decompressed chunk", "PUSHLOG_MAX_CHUNK_BYTES", 256 << 20)
# a store's Parquet table (a trials dataset of 1 000 trials has ~100 000 frame rows)
TABLE_ROWS: Final = Limit("rows of a store's table", "PUSHLOG_MAX_TABLE_ROWS", 5_000_000)
TABLE_BYTES: Final = Limit(
    "bytes of a store's table, decoded", "PUSHLOG_MAX_TABLE_BYTES", 512 << 20
)
# a ROS 1 bag record's header (a connection's holds its message definition: tens of kB)
BAG_HEADER_BYTES: Final = Limit(
    "bytes of a bag record header", "PUSHLOG_MAX_BAG_HEADER_BYTES", 4 << 20
)


# libyaml's parser where PyYAML was built with it: three times faster on a 1 MB scene
_LOADER: Final = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _expanded(node: yaml.Node, path: Path | str) -> int:
    """Count the values a node stands for with every alias expanded (memoised, so linear).

    Both bounds are read once: the walk visits every node of a document of up to a million.
    """
    max_depth, max_nodes = YAML_DEPTH.value, YAML_NODES.value
    memo: dict[int, int] = {}

    def walk(node: yaml.Node, depth: int) -> int:
        key = id(node)
        if key in memo:
            return memo[key]
        if depth > max_depth:
            YAML_DEPTH.check(path, depth, "the nesting")
        n = 1
        if isinstance(node, yaml.SequenceNode):
            n += sum(walk(c, depth + 1) for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            n += sum(walk(k, depth + 1) + walk(v, depth + 1) for k, v in node.value)
        memo[key] = n
        if n > max_nodes:
            YAML_NODES.check(path, n, "the document")
        return n

    return walk(node, 0)


_KINDS = {
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a pipe (FIFO)",
    stat.S_IFSOCK: "a socket",
    stat.S_IFDIR: "a directory",
}


def special_kind(mode: int) -> str | None:
    """Return what a file of ``mode`` is when it is not a regular file (None for one)."""
    if stat.S_ISREG(mode):
        return None
    return _KINDS.get(stat.S_IFMT(mode), "not a regular file")


def open_regular(path: Path, what: str) -> BinaryIO:
    """Open a file for reading, refusing a special one before reading a byte.

    Opened non-blocking, so that a FIFO with no writer is refused instead of waited for.

    Raises:
        ConfigError: if ``path`` is a device, a FIFO, a socket or a directory.
        OSError: if it cannot be opened.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    kind = special_kind(os.fstat(fd).st_mode)
    if kind is not None:
        os.close(fd)
        raise ConfigError(path, f"{what} is {kind}, not a file", "give the path of a file")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_capped(path: Path, what: str, fix: str, limit: Limit = FILE_BYTES) -> bytes:
    """Read a whole regular file of at most ``limit`` bytes.

    A special file (``/dev/zero``, a FIFO) has no size to check before reading: it is
    refused rather than read without end; the cap is checked again while reading (a file
    that grows).

    Raises:
        ConfigError: on a missing, unreadable, special or oversized file.
    """
    try:
        with open_regular(path, what) as f:
            bound = limit.value
            limit.check(path, os.fstat(f.fileno()).st_size, f"{what}'s size")
            data = f.read(bound + 1)
    except OSError as err:
        raise ConfigError(path, f"cannot read {what} ({err.strerror or err})", fix) from err
    limit.check(path, len(data), f"{what}'s size")
    return data


def load_yaml(path: Path, what: str, fix: str) -> object:
    """Parse a YAML file within the limits; ``what`` names it in errors (``"the scene"``).

    Raises:
        ConfigError: one line, naming the file, on a missing, unreadable, special,
            oversized, invalid or too deeply nested / too expanding document, with ``fix``
            as the way out.
    """
    if not path.exists():
        raise ConfigError(path, f"cannot read {what} (No such file or directory)", "check the path")
    data = read_capped(path, what, fix)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(path, f"cannot read {what} ({_one_line(err)})", fix) from err
    return parse_yaml(text, path, what, fix)


def parse_yaml(text: str, path: Path | str, what: str, fix: str) -> object:
    """Parse YAML text within the limits (see :func:`load_yaml`).

    Raises:
        ConfigError: as :func:`load_yaml`.
    """
    loader = _LOADER(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _expanded(node, path)
        return loader.construct_document(node)
    except yaml.YAMLError as err:
        raise ConfigError(path, f"{what} is not valid YAML ({_one_line(err)})", fix) from err
    except RecursionError as err:
        raise ConfigError(path, f"{what} is nested too deeply", fix) from err
    finally:
        loader.dispose()


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).replace('in "<unicode string>", ', "at ").split())
    return text if len(text) <= 300 else text[:300] + " …"
