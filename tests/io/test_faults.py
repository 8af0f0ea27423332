"""Faults of the machine and the file system: a one-line error, the old output intact.

A full disk is the file-size limit of the child process (``RLIMIT_FSIZE``: every write past
it fails with EFBIG, as a full disk fails with ENOSPC) — it needs no root and no mount.
Symbolic links and names are planted the way a careless or hostile neighbour would.
"""

from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from pushlog.cli import cli
from pushlog.errors import OutputExistsError, PushlogError
from pushlog.io.atomic import (
    NAME_MAX,
    OutputPathError,
    OutputWriteError,
    atomic_path,
    output_lock,
    sibling_name,
    write_error,
)
from pushlog.io.store.library import load_library, save_library
from pushlog.sim.session import partial_dir
from pushlog.types.library import Library

MAP = Path(__file__).resolve().parents[2] / "datasets" / "maps" / "cluttered_room.yaml"


def _limited(max_bytes: int) -> None:
    """In the child: writes beyond ``max_bytes`` fail (EFBIG) instead of killing it."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (max_bytes, max_bytes))


def _pushlog(
    *args: str, cwd: Path, max_bytes: int | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pushlog.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
        preexec_fn=None if max_bytes is None else (lambda: _limited(max_bytes)),
    )


def _ids(lib: Library) -> list[tuple[int, int]]:
    return [(s.sequence_id, s.stats.n) for s in lib.sequences]


def test_a_full_disk_is_one_line_and_the_old_output_stays(library: Library, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    save_library(library, lib)
    before = sorted(p.name for p in tmp_path.iterdir())
    plan = ["plan", "--library", "lib", "--map", str(MAP), "--start", "4.5", "5.2", "0"]
    plan += ["--goal", "8.5", "4.8", "0", "--tries", "4"]
    first = _pushlog(*plan, "--out", "p.mcap", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    old = (tmp_path / "p.mcap").read_bytes()
    for args in (
        [*plan, "--out", "p.mcap", "--force"],  # a plan MCAP (a file)
        ["library", "export", "lib", "--json", "--out", "lib.json"],
    ):
        run = _pushlog(*args, cwd=tmp_path, max_bytes=4096)
        lines = run.stderr.strip().splitlines()
        assert run.returncode == 2, run.stderr
        assert len(lines) == 1, run.stderr
        assert "cannot write it: File too large" in lines[0]
        assert "Traceback" not in run.stderr
    assert (tmp_path / "p.mcap").read_bytes() == old
    assert _ids(load_library(lib)) == _ids(library)
    # nothing left behind: no temporary directory, no lock, no half-written export
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*before, "p.mcap"])


def test_a_library_write_on_a_full_disk_leaves_the_old_library(
    library: Library, tmp_path: Path
) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    code = (
        "import pickle, sys; from pathlib import Path; "
        "from pushlog.io.store.library import save_library; "
        "from pushlog.errors import PushlogError\n"
        "lib = pickle.loads(Path(sys.argv[2]).read_bytes())\n"
        "try:\n    save_library(lib, Path(sys.argv[1]), overwrite=True)\n"
        "except PushlogError as e:\n    print(type(e).__name__, e)\n"
    )
    import pickle

    blob = tmp_path / "lib.pickle"
    blob.write_bytes(pickle.dumps(library))
    run = subprocess.run(
        [sys.executable, "-c", code, str(out), str(blob)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
        preexec_fn=lambda: _limited(2048),
    )
    assert run.stdout.startswith("OutputWriteError"), run.stdout + run.stderr
    assert f"{out}: cannot write it" in run.stdout
    assert _ids(load_library(out)) == _ids(library)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib", "lib.pickle"]


@pytest.mark.parametrize(
    ("code", "fix"),
    [
        (errno.ENOSPC, "the disk is full"),
        (errno.EROFS, "read-only"),
        (errno.EACCES, "permission"),
        (errno.ENAMETOOLONG, "shorter --out"),
    ],
)
def test_each_cause_has_its_own_way_out(code: int, fix: str) -> None:
    err = write_error(Path("out.mcap"), OSError(code, os.strerror(code)))
    assert str(err).startswith(f"out.mcap: cannot write it: {os.strerror(code)}; ")
    assert fix in str(err)
    # pyarrow names the errno in its text only
    arrow = write_error(Path("t"), OSError(f"Error writing bytes. Detail: [errno {code}] x"))
    assert os.strerror(code) in str(arrow)


def test_a_planted_lock_link_is_not_followed(tmp_path: Path) -> None:
    out = tmp_path / "p.mcap"
    victim = tmp_path / "elsewhere" / "victim"
    victim.parent.mkdir()
    (tmp_path / ".p.mcap.lock").symlink_to(victim)
    with pytest.raises(PushlogError, match="symbolic link pushlog did not make"):  # noqa: SIM117
        with atomic_path(out) as tmp:
            tmp.write_bytes(b"x")
    assert not victim.exists()
    assert not out.exists()


def test_a_users_directory_named_like_a_temporary_is_left_alone(tmp_path: Path) -> None:
    out = tmp_path / "p.mcap"
    for name in (".p.mcap.mybackup.tmp", ".p.mcap.abcd1234.tmp"):  # the second: mkdtemp's shape
        (tmp_path / name).mkdir()
        (tmp_path / name / "precious").write_text("mine")
    (tmp_path / ".p.mcap.link0000.tmp").symlink_to(tmp_path / ".p.mcap.mybackup.tmp")
    with atomic_path(out) as tmp:
        tmp.write_bytes(b"x")
    for name in (".p.mcap.mybackup.tmp", ".p.mcap.abcd1234.tmp"):
        assert (tmp_path / name / "precious").read_text() == "mine"
    assert (tmp_path / ".p.mcap.link0000.tmp").is_symlink()


def test_a_killed_writers_temporary_is_removed(tmp_path: Path) -> None:
    out = tmp_path / "p.mcap"
    killed = (
        "import os, signal, sys; from pathlib import Path; "
        "from pushlog.io.atomic import atomic_path\n"
        "with atomic_path(Path(sys.argv[1])) as tmp:\n"
        "    tmp.write_bytes(b'half')\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    run = subprocess.run([sys.executable, "-c", killed, str(out)], check=False, timeout=120)
    assert run.returncode == -signal.SIGKILL
    left = sorted(p.name for p in tmp_path.iterdir())
    assert len(left) == 2, left  # its lock and its marked temporary
    with atomic_path(out) as tmp:
        tmp.write_bytes(b"whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.mcap"]
    assert out.read_bytes() == b"whole"


def test_a_long_name_gets_short_locks_and_temporaries(tmp_path: Path) -> None:
    out = tmp_path / ("a" * 250 + ".mcap")  # 255 bytes: a valid name, the longest
    assert len(os.fsencode(sibling_name(out, "lock"))) <= NAME_MAX
    assert sibling_name(out, "lock") != sibling_name(tmp_path / ("a" * 250 + ".mcaq"), "lock")
    with atomic_path(out) as tmp:
        tmp.write_bytes(b"x")
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]
    assert sibling_name(Path("p.mcap"), "lock") == ".p.mcap.lock"  # short names unchanged


def test_no_output_inside_a_store_or_below_a_file(library: Library, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    save_library(library, lib)
    manifest = (lib / "manifest.json").read_bytes()
    runner = CliRunner()
    res = runner.invoke(
        cli,
        ["library", "export", str(lib), "--json", "--out", str(lib / "manifest.json"), "--force"],
    )
    assert res.exit_code != 0
    assert isinstance(res.exception, OutputPathError)
    assert "inside the pushlog store" in str(res.exception)
    assert (lib / "manifest.json").read_bytes() == manifest
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputPathError, match="is a file, not a directory"):  # noqa: SIM117
        with atomic_path(tmp_path / "afile" / "p.mcap") as tmp:
            tmp.write_bytes(b"x")


def test_no_command_writes_over_a_file_without_force(library: Library, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    save_library(library, lib)
    runner = CliRunner()
    cases = {
        "thesis.png": ["library", "plot", str(lib), "--out"],
        "data.json": ["library", "export", str(lib), "--json", "--out"],
        "photo.png": ["scene", "office", "--seed", "0", "--out", str(tmp_path / "s.yaml"), "--png"],
    }
    for name, args in cases.items():
        target = tmp_path / name
        target.write_text("the user's own file")
        res = runner.invoke(cli, [*args, str(target)])
        assert isinstance(res.exception, OutputExistsError), (name, res.output)
        assert target.read_text() == "the user's own file", name
        target.unlink()
        assert runner.invoke(cli, [*args, str(target)]).exit_code == 0, name
        made = target.stat().st_mtime_ns
        res = runner.invoke(cli, [*args, str(target)])
        assert isinstance(res.exception, OutputExistsError), name
        res = runner.invoke(cli, [*args, str(target), "--force"])
        assert res.exit_code == 0, (name, res.output)
        assert target.stat().st_mtime_ns >= made
    res = runner.invoke(cli, ["library", "plot", str(lib), "--out", str(tmp_path / "adir")])
    assert isinstance(res.exception, OutputPathError)
    assert "suffix of its format" in str(res.exception)


def test_a_second_recorder_of_one_output_fails_at_once(tmp_path: Path) -> None:
    out = tmp_path / "r.mcap"
    runner = CliRunner()
    with output_lock(partial_dir(out)):
        res = runner.invoke(
            cli,
            ["record", "--object", "chair", "--configs", "2", "--trials", "1", "--out", str(out)],
        )
    assert isinstance(res.exception, PushlogError), res.output
    assert "another pushlog is writing" in str(res.exception)
    assert not partial_dir(out).exists()


def test_a_recording_the_disk_stops_before_any_trial_leaves_nothing(tmp_path: Path) -> None:
    args = ["record", "--object", "chair", "--configs", "2", "--trials", "1", "--out", "r.mcap"]
    run = _pushlog(*args, cwd=tmp_path, max_bytes=16)
    assert run.returncode == 2, run.stderr
    assert "cannot write it: File too large" in run.stderr
    assert "Traceback" not in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_error_writing_stdout_is_one_line(library: Library, tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    save_library(library, lib)
    with Path("/dev/full").open("w") as full:
        run = subprocess.run(
            [sys.executable, "-m", "pushlog.cli", "library", "show", str(lib)],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
            timeout=120,
        )
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        "pushlog: error: standard output: No space left on device; send it elsewhere (or use --out)"
    ]


def test_output_write_error_survives_a_process_boundary() -> None:
    import pickle

    err = OutputWriteError("x.mcap", "No space left on device", "free space")
    again = pickle.loads(pickle.dumps(err))  # noqa: S301 - our own object
    assert str(again) == str(err)


_ALTERNATE = """
import pickle, sys
from pathlib import Path
from pushlog.io.store.library import save_library
libs = pickle.loads(Path(sys.argv[2]).read_bytes())
print("ready", flush=True)
k = 0
for line in sys.stdin:  # one replacement per line, as one `build-library --force` would
    k += 1
    save_library(libs[k % 2], Path(sys.argv[1]), overwrite=True)
    print("done", flush=True)
"""


def test_a_library_read_while_it_is_replaced_has_the_hash_of_what_was_read(
    library: Library, tmp_path: Path
) -> None:
    """The torn read of the issue: a plan recorded one library's hash with the other's steps.
    A writer alternates two libraries under one name, one replacement each time it is told,
    while this reads; every snapshot's hash must be the hash of the library it returned
    (each hash known beforehand from a quiet copy)."""
    import dataclasses
    import pickle

    from pushlog.io.store import content_hash
    from pushlog.io.store.library import load_library_snapshot

    other = dataclasses.replace(library, sequences=library.sequences[:-1])
    truth = {}
    for k, lib in enumerate((library, other)):
        quiet = tmp_path / f"quiet{k}"
        save_library(lib, quiet)
        truth[content_hash(quiet)] = _ids(lib)
    assert len(truth) == 2
    out = tmp_path / "lib"
    save_library(library, out)
    blob = tmp_path / "libs.pickle"
    blob.write_bytes(pickle.dumps((library, other)))
    proc = subprocess.Popen(
        [sys.executable, "-c", _ALTERNATE, str(out), str(blob)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdin is not None
        assert proc.stdout.readline().strip() == "ready"
        seen = set()
        for _ in range(150):
            proc.stdin.write("replace\n")
            proc.stdin.flush()  # the writer replaces it while this reads it
            lib, sha = load_library_snapshot(out)
            assert proc.stdout.readline().strip() == "done"  # one write at a time
            assert sha in truth, "a hash of neither library"
            assert _ids(lib) == truth[sha], "the hash of one library with the steps of the other"
            seen.add(sha)
    finally:
        proc.kill()
        proc.wait()
    assert len(seen) == 2  # both versions were read while the writer ran


# ----------------------------------------------------------------------------------------
# Bombs: small files that claim or hold far more than they are


def _mcap_with_chunk(path: Path, *, claim: int | None, padding: int) -> Path:
    """Write a summary-less MCAP of one zstd chunk (no content size in the frame, as a
    streaming compressor writes it) that claims ``claim`` bytes decompressed."""
    import zlib

    import zstandard
    from mcap.data_stream import RecordBuilder
    from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema

    inner = RecordBuilder()
    Schema(id=1, name="std_msgs/msg/Float64", encoding="ros2msg", data=b"float64 data").write(inner)
    Channel(id=1, schema_id=1, topic="/x", message_encoding="cdr", metadata={}).write(inner)
    for k in range(3):
        Message(
            channel_id=1, sequence=k, log_time=k, publish_time=k, data=bytes(4) + bytes(8)
        ).write(inner)
    raw = inner.end() + bytes(padding)
    packed = zstandard.ZstdCompressor(write_content_size=False).compress(raw)
    out = RecordBuilder()
    Header(profile="ros2", library="bomb").write(out)
    Chunk(
        message_start_time=0,
        message_end_time=2,
        uncompressed_size=len(raw) if claim is None else claim,
        uncompressed_crc=zlib.crc32(raw),
        compression="zstd",
        data=packed,
    ).write(out)
    DataEnd(data_section_crc=0).write(out)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(out)
    magic = b"\x89MCAP0\r\n"
    path.write_bytes(magic + out.end() + magic)
    return path


def test_an_mcap_chunk_claiming_a_terabyte_is_refused_before_it_is_inflated(
    tmp_path: Path,
) -> None:
    from pushlog.io.reader import open_log

    honest = _mcap_with_chunk(tmp_path / "honest.mcap", claim=None, padding=0)
    with open_log(honest) as log:
        assert log.message_count == 3  # the construction itself is a readable log
    bomb = _mcap_with_chunk(tmp_path / "bomb.mcap", claim=1 << 40, padding=0)
    assert bomb.stat().st_size < 1000
    runner = CliRunner()
    for args in (["info", str(bomb)], ["ingest", str(bomb), "--out", str(tmp_path / "t")]):
        res = runner.invoke(cli, args)
        assert isinstance(res.exception, PushlogError), (args, res.exception)
        assert "a chunk's decompressed size is 1.1e+12, more than the limit" in str(res.exception)
        assert "PUSHLOG_MAX_CHUNK_BYTES" in str(res.exception)
    assert not (tmp_path / "t").exists()


def test_an_mcap_chunk_holding_more_than_it_claims_is_damage_not_a_gigabyte(
    tmp_path: Path,
) -> None:
    from pushlog.io.reader import open_log

    bomb = _mcap_with_chunk(tmp_path / "lie.mcap", claim=200, padding=20_000_000)
    assert bomb.stat().st_size < 10_000  # 20 MB of zeros in a few kB
    with pytest.raises(PushlogError, match="a chunk holds 201 bytes where it claims 200"):
        open_log(bomb)


def test_a_bag_record_header_past_the_limit_is_refused(tmp_path: Path) -> None:
    import struct

    from pushlog.io.reader import open_log

    bag = tmp_path / "big.bag"
    # a bag header record (op 0x03), then a record whose header claims 30 MB
    head = b"".join(
        struct.pack("<I", len(f)) + f
        for f in (b"op=\x03", b"index_pos=" + bytes(8), b"conn_count=" + bytes(4))
    )
    body = b"#ROSBAG V2.0\n" + struct.pack("<I", len(head)) + head + struct.pack("<I", 0)
    bag.write_bytes(body + struct.pack("<I", 30 << 20) + bytes(64))
    with pytest.raises(PushlogError, match=r"a record header is 3.146e\+07, more than the limit"):
        open_log(bag)


def test_a_glob_through_symlink_loops_ends(tmp_path: Path) -> None:
    """Two links pointing up the tree: ``**`` must not walk into them (it did, for ever)."""
    sample = Path(__file__).resolve().parents[2] / "datasets" / "samples" / "chair_pushes.mcap"
    (tmp_path / "d" / "sub").mkdir(parents=True)
    (tmp_path / "d" / "b.mcap").write_bytes(sample.read_bytes())
    (tmp_path / "d" / "sub" / "a.mcap").write_bytes(sample.read_bytes())
    (tmp_path / "d" / "sub" / "up").symlink_to("..")
    (tmp_path / "d" / "sub" / "up2").symlink_to("../..")
    code = (
        "import sys; from pushlog.io.reader import expand_logs; "
        "print(*expand_logs([sys.argv[1], sys.argv[2]]))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code, "d/**/*.mcap", str(tmp_path / "d" / "**" / "a.mcap")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
        timeout=120,  # a walk into the loops does not end: fail instead of hanging the suite
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["d/b.mcap", "d/sub/a.mcap", str(tmp_path / "d/sub/a.mcap")]


def test_a_store_table_past_the_row_limit_is_refused_before_decoding(
    library: Library, tmp_path: Path
) -> None:
    lib = tmp_path / "lib"
    save_library(library, lib)
    os.environ["PUSHLOG_MAX_TABLE_ROWS"] = "10"  # a 40 M-row table, scaled down
    try:
        with pytest.raises(PushlogError, match=r"the table's rows is \d+, more than the limit"):
            load_library(lib)
    finally:
        del os.environ["PUSHLOG_MAX_TABLE_ROWS"]
    assert _ids(load_library(lib)) == _ids(library)


def test_a_manifest_past_its_cap_is_damage_not_gigabytes(library: Library, tmp_path: Path) -> None:
    from pushlog.io.store import MAX_MANIFEST_BYTES
    from pushlog.io.store.library import LibraryError

    lib = tmp_path / "lib"
    save_library(library, lib)
    with (lib / "manifest.json").open("ab") as f:
        f.write(b" " * MAX_MANIFEST_BYTES)  # still valid JSON, and checksummed content intact
    with pytest.raises(LibraryError, match=r"damaged manifest\.json"):
        load_library(lib)


def test_a_store_file_replaced_by_a_fifo_is_refused_not_waited_for(
    library: Library, tmp_path: Path
) -> None:
    from pushlog.io.store.library import LibraryError

    lib = tmp_path / "lib"
    save_library(library, lib)
    (lib / "sequences.parquet").unlink()
    os.mkfifo(lib / "sequences.parquet")
    with pytest.raises(LibraryError, match="is a pipe"):
        load_library(lib)


def _db3_bag(tmp_path: Path, name: str, *statements: str) -> Path:
    import shutil
    import sqlite3

    sample = Path(__file__).resolve().parents[2] / "datasets" / "samples" / "chair_pushes_sqlite3"
    bag = tmp_path / name
    shutil.copytree(sample, bag)
    db = sqlite3.connect(next(bag.glob("*.db3")))
    for sql in statements:
        db.execute(sql)
    db.commit()
    db.close()
    return bag


def test_a_db3_with_an_endless_view_for_a_table_is_refused_not_run(tmp_path: Path) -> None:
    from pushlog.io.reader import open_log

    with open_log(_db3_bag(tmp_path, "plain")) as log:
        assert log.message_count > 0  # the copy itself reads
    bag = _db3_bag(
        tmp_path,
        "view",
        "ALTER TABLE message_definitions RENAME TO old",
        "CREATE VIEW message_definitions AS WITH RECURSIVE r(id, topic_type, encoding, "
        "encoded_message_definition, type_description_hash) AS (SELECT 1, 'a', 'b', 'c', 'd' "
        "UNION ALL SELECT id + 1, topic_type, encoding, encoded_message_definition, "
        "type_description_hash FROM r) SELECT * FROM r",
    )
    with pytest.raises(PushlogError, match="'message_definitions' is a view, not a table"):
        open_log(bag)


def test_a_db3_definition_past_the_limit_is_refused_before_it_is_loaded(tmp_path: Path) -> None:
    from pushlog.io.reader import open_log

    bag = _db3_bag(
        tmp_path,
        "blob",
        "INSERT INTO message_definitions VALUES (99, 'x/msg/Y', 'ros2msg', zeroblob(5000000), '')",
    )
    with pytest.raises(PushlogError, match=r"a message_definitions\.encoded_message_definition"):
        open_log(bag)


def test_force_over_a_link_replaces_the_link_never_its_target(tmp_path: Path) -> None:
    users = tmp_path / "userdir"
    users.mkdir()
    (users / "precious").write_text("mine")
    for name, kind in (("dir-link", "dir"), ("file-link", "file")):
        link = tmp_path / name
        link.symlink_to(users if kind == "dir" else users / "precious")
        with atomic_path(link, overwrite=True) as tmp:
            if kind == "dir":
                tmp.mkdir()
                (tmp / "manifest.json").write_text("{}")
            else:
                tmp.write_text("new")
        assert not link.is_symlink()
        assert (link / "manifest.json").is_file() if kind == "dir" else link.read_text() == "new"
    assert sorted(p.name for p in users.iterdir()) == ["precious"]
    assert (users / "precious").read_text() == "mine"


def test_an_mcap_chunk_of_zeros_is_damage_not_millions_of_empty_records(tmp_path: Path) -> None:
    """Opcode 0x00 is reserved in MCAP; mcap's reader skips it as an unknown record, so a
    chunk padded with 30 MB of zeros took seconds per chunk. It is damage at its first."""
    from pushlog.io.reader import open_log

    bomb = _mcap_with_chunk(tmp_path / "zeros.mcap", claim=None, padding=3_000_000)
    with pytest.raises(PushlogError, match="reserved opcode 0x00"):
        open_log(bomb)


def test_every_name_pushlog_derives_from_a_valid_output_name_is_valid() -> None:
    from pushlog.apps.pipeline import stamp_path

    for stem in ("r", "r" * 240, "é" * 120):  # 1 to 250 bytes (é is two)
        out = Path(stem + ".mcap")
        assert len(os.fsencode(out.name)) <= NAME_MAX
        for derived in (partial_dir(out), stamp_path(out), Path(sibling_name(out, "lock"))):
            assert len(os.fsencode(derived.name)) <= NAME_MAX, derived.name
    assert partial_dir(Path("r.mcap")).name == "r.mcap.partial"  # short names as they were
    assert stamp_path(Path("o/lib")).name == ".lib.pushlog-stage.json"
    assert partial_dir(Path("a" * 250)) != partial_dir(Path("a" * 249 + "b"))


def test_a_log_that_is_a_fifo_or_a_device_is_named_as_such(tmp_path: Path) -> None:
    from pushlog.io.reader import open_log

    fifo = tmp_path / "run.mcap"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "a pipe"), (Path("/dev/zero"), "a character device")):
        with pytest.raises(PushlogError, match=f"is {kind}.*, not a log file"):
            open_log(path)
