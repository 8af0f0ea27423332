"""ROS 1 bags pushlog writes, read by the reference implementation: Debian's python3-rosbag.

`make test` installs python3-rosbag, python3-roslz4 and the standard message packages from
Debian; the checks run in Debian's own Python (/usr/bin/python3), where those live, in a
subprocess. Every message is read and deserialized — the standard types with the installed
genpy classes (their md5 must match), pushlog's own types with the classes rosbag builds
from the definitions in the bag.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pushlog.samples import default_pushes, write_session
from tests.conftest import SAMPLES

DEBIAN_PYTHON = Path("/usr/bin/python3")

READ_ALL = textwrap.dedent(
    """
    import json, sys
    import rosbag, roslib.message
    out = {}
    for path in sys.argv[1:]:
        bag = rosbag.Bag(path)
        n = standard = 0
        types = {}
        for topic, raw, t in bag.read_messages(raw=True):
            msgtype, data, md5, pos, pytype = raw
            cls = roslib.message.get_message_class(msgtype)
            if cls is not None and cls._md5sum == md5:
                cls().deserialize(data)
                standard += 1
            else:
                pytype().deserialize(data)
            types[msgtype] = types.get(msgtype, 0) + 1
            n += 1
        chunks = [(c.pos, sum(c.connection_counts.values())) for c in bag._chunks]
        out[path] = {"indexed": bag.get_message_count(), "read": n, "standard": standard,
                     "types": types, "chunks": chunks}
    print(json.dumps(out))
    """
)


def _reference(*args: str, script: str = READ_ALL) -> dict[str, dict[str, object]]:
    if not DEBIAN_PYTHON.exists():
        pytest.fail("Debian's python3 is missing: `make test` installs it with python3-rosbag")
    run = subprocess.run(
        [str(DEBIAN_PYTHON), "-c", script, *args],
        capture_output=True,
        text=True,
        check=False,
        env={k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")},
    )
    assert run.returncode == 0, run.stderr[-2000:]
    out: dict[str, dict[str, object]] = json.loads(run.stdout)
    return out


STANDARD = {"tf2_msgs/TFMessage", "geometry_msgs/Twist", "geometry_msgs/PoseStamped"}


def test_the_reference_rosbag_reads_every_message_of_the_shipped_bags() -> None:
    bags = [str(SAMPLES / "chair_pushes.bag"), str(SAMPLES / "chair_joystick.bag")]
    out = _reference(*bags)
    for path in bags:
        r = out[path]
        assert r["read"] == r["indexed"] and int(r["read"]) > 1000, r  # type: ignore[call-overload]
        types = r["types"]
        assert isinstance(types, dict)
        assert STANDARD & set(types) and "std_msgs/String" in types  # the metadata topic
        # every message of a standard type went through the installed genpy class
        assert int(r["standard"]) >= sum(
            types[t] for t in STANDARD | {"std_msgs/String"} if t in types
        )  # type: ignore[call-overload]
    assert "pushlog_msgs/TrialEvent" in out[bags[0]]["types"]  # type: ignore[operator]


def test_the_reference_rosbag_reads_a_recorded_bag(tmp_path: Path) -> None:
    """A pybullet recording written with ``pushlog record --format ros1``."""
    bag = tmp_path / "chair.bag"
    run = subprocess.run(
        [
            *(sys.executable, "-m", "pushlog.cli", "-q", "record", "--configs", "3"),
            *("--trials", "1", "--format", "ros1", "--out", str(bag)),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    r = _reference(str(bag))[str(bag)]
    assert r["read"] == r["indexed"] and int(r["read"]) > 100  # type: ignore[call-overload]


def test_rosbag_reindex_recovers_a_bag_cut_short(tmp_path: Path) -> None:
    """A bag cut at 70 % of its bytes (a crash, a full disk): `rosbag reindex` gives back
    every message of the chunks that were complete, ≥ 90 % of those that began before the
    cut."""
    if shutil.which("rosbag") is None:
        pytest.fail("Debian's rosbag command is missing: `make test` installs python3-rosbag")
    full = tmp_path / "full.bag"
    write_session(full, pushes=default_pushes() * 6, events=True)
    whole = _reference(str(full))[str(full)]
    cut = int(full.stat().st_size * 0.7)
    chunks = whole["chunks"]
    assert isinstance(chunks, list) and len(chunks) >= 20
    complete = sum(
        n for (pos, n), nxt in zip(chunks, [*chunks[1:], [10**12, 0]], strict=True) if nxt[0] <= cut
    )
    begun = sum(n for pos, n in chunks if pos < cut)
    short = tmp_path / "short.bag"
    short.write_bytes(full.read_bytes()[:cut])
    run = subprocess.run(
        ["rosbag", "reindex", str(short)], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stderr
    back = _reference(str(short))[str(short)]
    assert int(back["read"]) >= complete  # type: ignore[call-overload]
    assert int(back["read"]) >= 0.9 * begun  # type: ignore[call-overload]
    # and `rosbag decompress` rewrites it without an error
    run = subprocess.run(
        ["rosbag", "decompress", str(full)], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0 and "ERROR" not in run.stdout + run.stderr, run.stdout + run.stderr
    again = _reference(str(full))[str(full)]
    assert again["read"] == whole["read"]
