"""rosbag2's SQLite storage: ``pushlog record --format ros2 --storage sqlite3``.

The bag is read back without rosbags (the library that wrote it): Python's sqlite3 opens
the ``.db3`` as rosbag2's readers do, each topic's type definition comes from the
database's own ``message_definitions`` table (where rosbag2 keeps it since Iron), and every
message is decoded with Foxglove's ``mcap_ros2`` CDR decoder from that text — pushlog's
custom types included.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import yaml
from click.testing import CliRunner
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from pushlog.cli import cli
from pushlog.io.reader import open_log


def _record(out: Path, *extra: str) -> None:
    args = ["-q", "record", "--configs", "2", "--trials", "1", "--out", str(out), *extra]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output


def test_record_writes_a_sqlite3_bag_an_independent_reader_decodes(tmp_path: Path) -> None:
    out = tmp_path / "chair_bag"
    _record(out, "--format", "ros2", "--storage", "sqlite3")
    dbs = sorted(out.glob("*.db3"))
    assert len(dbs) == 1 and not list(out.glob("*.mcap"))
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "sqlite3"

    db = sqlite3.connect(f"file:{dbs[0]}?mode=ro", uri=True)
    definitions = {
        name: (encoding, text)
        for name, encoding, text in db.execute(
            "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
        )
    }
    topics = {tid: (name, t) for tid, name, t in db.execute("SELECT id, name, type FROM topics")}
    factory = DecoderFactory()
    decoders = {}
    for tid, (_, msgtype) in topics.items():
        encoding, text = definitions[msgtype]  # every type's definition is in the bag
        assert encoding == "ros2msg" and text
        decoder = factory.decoder_for("cdr", Schema(tid, text.encode(), "ros2msg", msgtype))
        assert decoder is not None
        decoders[tid] = decoder
    decoded: dict[str, int] = {}
    events = []
    for tid, data in db.execute("SELECT topic_id, data FROM messages ORDER BY timestamp"):
        msg = decoders[tid](data)
        msgtype = topics[tid][1]
        decoded[msgtype] = decoded.get(msgtype, 0) + 1
        if msgtype == "pushlog_msgs/msg/TrialEvent":
            events.append((msg.kind, msg.object, msg.trial))
    db.close()

    total = sum(decoded.values())
    assert total == meta["message_count"] > 100
    assert {"tf2_msgs/msg/TFMessage", "geometry_msgs/msg/Twist"} <= set(decoded)
    # the custom type decoded from the bag's own definition: both trials start and end
    assert [e for e in events if e[0] == 0] == [(0, "chair", 0), (0, "chair", 1)]
    assert sum(1 for e in events if e[0] == 4) == 2
    # and pushlog reads the same messages
    with open_log(out) as log:
        assert log.message_count == total


def test_storage_applies_to_ros2_bags_only(tmp_path: Path) -> None:
    r = CliRunner().invoke(
        cli, ["record", "--storage", "sqlite3", "--out", str(tmp_path / "c.mcap")]
    )
    assert r.exit_code == 2 and "--format ros2" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "c.mcap").exists()


def test_quiet_record_still_says_what_it_wrote(tmp_path: Path) -> None:
    """``-q`` silences progress and notes (stderr); the result line is on stdout."""
    out = tmp_path / "c.mcap"
    runner = CliRunner()
    r = runner.invoke(cli, ["-q", "record", "--configs", "2", "--trials", "1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith(f"wrote {out} (mcap): 2 trials of 2 configurations")
    assert r.stderr == ""
    r = runner.invoke(cli, ["-q", "ingest", str(out), "--out", str(tmp_path / "trials")])
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith(f"wrote {tmp_path / 'trials'}: ") and r.stderr == ""
    # --json: the JSON alone on stdout
    args = ["-q", "record", "--configs", "2", "--trials", "1", "--out", str(out), "--force"]
    r = runner.invoke(cli, [*args, "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["trials"] == 2
