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

from pushlog.apps.samples import default_pushes, write_session
from pushlog.io.typestores import ros1_full_text, ros1_writer_typestore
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


ROS1_PACKAGES = {"std_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs", "tf2_msgs"}
ROS1_PACKAGES |= {"visualization_msgs"}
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
    """A pybullet recording written with ``pushlog record --format ros1``; and ``rosbag
    check`` finds nothing to migrate in it (as in the shipped bags)."""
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
    assert "pushlog_msgs/TrialEvent" in r["types"]  # type: ignore[operator]
    workspace = _build_pushlog_msgs(tmp_path / "ws")
    for path in (bag, SAMPLES / "chair_pushes.bag", SAMPLES / "chair_joystick.bag"):
        assert _rosbag_check(path, workspace) == "Bag file does not need any migrations."


# pushlog_msgs built as a user's catkin workspace builds it: genpy's generator run on the
# package's .msg files (pushlog/io/msg), the standard types they embed written out as .msg
# files from the installed classes. The classes' full texts are then genmsg's own
# composition, independent of the text pushlog writes into the bag.
BUILD_PUSHLOG_MSGS = textwrap.dedent(
    """
    import importlib, os, shutil, sys
    import genpy.generate_initpy, genpy.generator
    out, msgdir = sys.argv[1], sys.argv[2]
    sep = "\\n" + "=" * 80 + "\\n"
    search = {}
    for name in ("std_msgs/Header", "geometry_msgs/Pose2D", "geometry_msgs/Twist",
                 "geometry_msgs/Vector3"):
        pkg, typ = name.split("/")
        cls = getattr(importlib.import_module(pkg + ".msg"), typ)
        d = os.path.join(out, "share", pkg, "msg")
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, typ + ".msg"), "w") as f:
            f.write(cls._full_text.split(sep)[0])
        search[pkg] = [d]
    src = os.path.join(out, "share", "pushlog_msgs", "msg")
    os.makedirs(src)
    for f in ("TrialEvent.msg", "PlanStep.msg"):
        shutil.copy(os.path.join(msgdir, f), src)
    search["pushlog_msgs"] = [src]
    dest = os.path.join(out, "python", "pushlog_msgs", "msg")
    os.makedirs(dest)
    files = sorted(os.path.join(src, f) for f in os.listdir(src))
    sys.exit(genpy.generator.MsgGenerator().generate_messages("pushlog_msgs", files, dest, search)
             or genpy.generate_initpy.write_modules(dest)
             or open(os.path.join(out, "python", "pushlog_msgs", "__init__.py"), "w").close())
    """
)


def _debian_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return {**env, **extra}


def _build_pushlog_msgs(workspace: Path) -> Path:
    msgdir = Path(__file__).resolve().parents[2] / "pushlog" / "io" / "msg"
    run = subprocess.run(
        [str(DEBIAN_PYTHON), "-c", BUILD_PUSHLOG_MSGS, str(workspace), str(msgdir)],
        capture_output=True,
        text=True,
        check=False,
        env=_debian_env(),
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return workspace / "python"


def _rosbag_check(bag: Path, python_path: Path) -> str:
    if shutil.which("rosbag") is None:
        pytest.fail("Debian's rosbag command is missing: `make test` installs python3-rosbag")
    run = subprocess.run(
        ["rosbag", "check", str(bag)],
        capture_output=True,
        text=True,
        check=False,
        env=_debian_env(PYTHONPATH=str(python_path)),
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout.strip()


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


def test_full_texts_are_the_installed_classes(tmp_path: Path) -> None:
    """Every standard type pushlog knows the text of, composed as a bag's definition, equals
    the full text of ROS 1's installed genpy class (its own text, its embedded types' once
    each, in genmsg's order)."""
    store = ros1_writer_typestore()
    texts = {
        name: text
        for name in store.definitions  # every type it knows, not only those built so far
        if name.split("/")[0] in ROS1_PACKAGES and (text := ros1_full_text(store, name))
    }
    assert len(texts) >= 100
    wanted = tmp_path / "texts.json"
    wanted.write_text(json.dumps(texts))
    script = textwrap.dedent(
        """
        import json, sys, roslib.message
        wrong = []
        for name, text in json.load(open(sys.argv[1])).items():
            cls = roslib.message.get_message_class(name.replace("/msg/", "/"))
            if cls is not None and cls._full_text != text:
                wrong.append(name)
            elif cls is not None:
                wrong.append("")
        print(json.dumps({"out": {"wrong": [w for w in wrong if w], "same": wrong.count("")}}))
        """
    )
    out = _reference(str(wanted), script=script)["out"]
    assert out["wrong"] == [] and int(out["same"]) >= 100, out  # type: ignore[call-overload]
