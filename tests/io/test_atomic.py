"""Atomic outputs: never a moment without an output, never a user's directory replaced."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from pushlog.cli import cli
from pushlog.errors import OutputExistsError, PushlogError
from pushlog.io.atomic import OutputKindError, atomic_path
from pushlog.io.store.library import load_library, save_library
from pushlog.types.library import Library

# A writer that replaces the library at argv[1] forever (the test kills it).
_REWRITER = """
import pickle, sys
from pathlib import Path
from pushlog.io.store.library import save_library
lib = pickle.loads(Path(sys.argv[2]).read_bytes())
print("ready", flush=True)
while True:
    save_library(lib, Path(sys.argv[1]), overwrite=True)
"""


def _write_file(path: Path, data: bytes, *, overwrite: bool = False) -> None:
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_bytes(data)


def _write_dir(path: Path, files: dict[str, str]) -> None:
    with atomic_path(path, overwrite=True) as tmp:
        tmp.mkdir()
        for name, text in files.items():
            (tmp / name).write_text(text)


def _ids(lib: Library) -> list[tuple[int, int]]:
    return [(s.sequence_id, s.stats.n) for s in lib.sequences]


def _rewriter(library: Library, out: Path, tmp_path: Path) -> subprocess.Popen[str]:
    import pickle

    blob = tmp_path / "lib.pickle"
    blob.write_bytes(pickle.dumps(library))
    proc = subprocess.Popen(
        [sys.executable, "-c", _REWRITER, str(out), str(blob)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    return proc


def test_a_replaced_library_is_never_absent(library: Library, tmp_path: Path) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    proc = _rewriter(library, out, tmp_path)
    try:
        # poll while the other process replaces the directory again and again: with two
        # renames (old away, new in) the name is absent in between and this sees it
        for _ in range(300_000):
            assert (out / "manifest.json").is_file(), "the library vanished during a replace"
    finally:
        proc.kill()
        proc.wait()


def test_a_writer_killed_at_any_moment_leaves_a_whole_library(
    library: Library, tmp_path: Path
) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    for k in range(8):
        proc = _rewriter(library, out, tmp_path)
        time.sleep(0.01 + 0.013 * k)  # somewhere in a write; where does not matter
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert _ids(load_library(out)) == _ids(library)
    # the next writer clears what killed ones left behind
    save_library(library, out, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib", "lib.pickle"]


def test_a_second_writer_of_the_same_output_fails_at_once(tmp_path: Path) -> None:
    out = tmp_path / "plan.mcap"
    with atomic_path(out) as tmp:
        tmp.write_bytes(b"\x89MCAP0\r\n")
        with pytest.raises(PushlogError, match="another pushlog is writing this output"):
            _write_file(out, b"second", overwrite=True)
    assert out.read_bytes() == b"\x89MCAP0\r\n"
    with atomic_path(out, overwrite=True) as tmp:  # the lock is released
        tmp.write_bytes(b"\x89MCAP0\r\nnew")
    assert out.read_bytes().endswith(b"new")


def test_force_replaces_only_an_output_of_the_same_kind(library: Library, tmp_path: Path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    with pytest.raises(
        OutputKindError, match=r"not a 'pushlog library' store \(no readable manifest"
    ):
        save_library(library, mine, overwrite=True)
    assert (mine / "thesis.tex").read_text() == "years of work"

    trials = tmp_path / "trials"
    trials.mkdir()
    (trials / "manifest.json").write_text('{"kind": "pushlog trials"}')
    with pytest.raises(OutputKindError, match="its kind: 'pushlog trials'"):
        save_library(library, trials, overwrite=True)
    assert (trials / "manifest.json").is_file()

    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "summary.md").write_text("old")
    (bench / "mine.txt").write_text("mine")
    with pytest.raises(OutputKindError, match=r"holds mine\.txt that pushlog would not write"):
        _write_dir(bench, {"summary.md": "new"})
    _write_dir(bench, {"summary.md": "new", "mine.txt": "pushlog writes this one too"})
    assert (bench / "summary.md").read_text() == "new"

    notes = tmp_path / "notes.mcap"
    notes.write_text("plain text, not MCAP")
    with pytest.raises(OutputKindError, match=r"it is a text \.mcap file, the new output an MCAP"):
        _write_file(notes, b"\x89MCAP0\r\n", overwrite=True)
    assert notes.read_text() == "plain text, not MCAP"

    lib = tmp_path / "lib"
    save_library(library, lib)
    with pytest.raises(OutputExistsError):
        save_library(library, lib)
    save_library(library, lib, overwrite=True)
    assert _ids(load_library(lib)) == _ids(library)


def test_demo_force_leaves_a_users_directory_alone(tmp_path: Path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.csv").write_text("1,2,3")
    res = CliRunner().invoke(cli, ["demo", "--quick", "--out", str(mine), "--force"])
    assert res.exit_code != 0
    assert "not a pushlog demo directory" in str(res.exception)
    assert (mine / "data.csv").read_text() == "1,2,3"
