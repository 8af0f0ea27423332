"""What a library lacks for the closed loop (pushlog.library.gaps), and the fix it prints."""

from __future__ import annotations

import dataclasses
import json
import math
import shlex
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.cli import cli
from pushlog.library.gaps import library_gaps, lonely_drifts
from pushlog.types import OutcomeStats
from pushlog.types.library import Library

PRIMES = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47}


def _with(library: Library, outcomes: list[tuple[tuple[float, float, float], int]]) -> Library:
    """The first len(outcomes) sequences of ``library`` with these means and trial counts."""
    seqs = []
    for q, (mean, n) in zip(library.sequences, outcomes, strict=False):
        m2 = np.diag([0.02**2, 0.02**2, 0.02**2]) * (n - 1)
        seqs.append(dataclasses.replace(q, stats=OutcomeStats(n, np.array(mean), m2), kept=True))
    return dataclasses.replace(library, sequences=tuple(seqs))


def _kinds(lib: Library) -> list[str]:
    return [g.kind for g in library_gaps(lib)]


def test_a_library_with_nudges_mirror_pairs_and_trials_has_no_gap(library: Library) -> None:
    lib = _with(
        library,
        [((0.8, 0.0, 0.0), 8), ((0.2, 0.0, 0.0), 8), ((0.6, 0.3, 0.4), 8), ((0.6, -0.3, -0.4), 8)],
    )
    assert library_gaps(lib) == []


def test_each_gap_alone(library: Library) -> None:
    base = [((0.8, 0.0, 0.0), 8), ((0.2, 0.0, 0.0), 8), ((0.6, 0.3, 0.4), 8)]
    twin = ((0.6, -0.3, -0.4), 8)
    # one push of 3 trials
    assert _kinds(_with(library, [*base[:2], (base[2][0], 3), twin])) == ["few trials"]
    # the shortest push moves the object 0.3 m: not a nudge (0.29 m is)
    far = [((0.8, 0.0, 0.0), 8), ((0.3, 0.0, 0.0), 8), base[2], twin]
    assert _kinds(_with(library, far)) == ["no nudge"]
    assert _kinds(_with(library, [far[0], ((0.29, 0.0, 0.0), 8), base[2], twin])) == []
    # a push to one side with no mirror image: its twin on the same side is none
    lonely = _with(library, [*base, ((0.6, 0.3, 0.4), 8)])
    assert _kinds(lonely) == ["no mirrored twin"]
    assert {q.sequence_id for q in lonely_drifts(lonely)} == {
        lonely.sequences[2].sequence_id,
        lonely.sequences[3].sequence_id,
    }
    # the mirror image within the tolerances (0.1 m, 10°, or 30 % of the push) is a twin
    near = ((0.6 + 0.09, -0.3 + 0.09, -0.4 + math.radians(9)), 8)
    assert _kinds(_with(library, [*base, near])) == []
    off = ((0.6, -0.3 + 0.12, -0.4), 8)  # 0.12 m across: more than max(0.1, 0.3 · 0.3)
    assert _kinds(_with(library, [*base, off])) == ["no mirrored twin"]
    # straight pushes need no twin: y within 0.1 m and θ within 10°
    straight = [((0.8, 0.09, math.radians(9)), 8), ((0.2, 0.0, 0.0), 8)]
    assert _kinds(_with(library, straight)) == []


def test_every_fix_is_a_command_line_pushlog_accepts(library: Library) -> None:
    """Each fix parses as pushlog command lines (click, without running them), with a prime
    number of configurations as the recorder requires."""
    lib = _with(library, [((0.8, 0.0, 0.0), 3), ((0.6, 0.3, 0.4), 3), ((0.5, -0.4, 0.6), 3)])
    gaps = library_gaps(lib)
    assert [g.kind for g in gaps] == ["few trials", "no nudge", "no mirrored twin"]
    for gap in gaps:
        for part in gap.fix.replace("LIBRARY", "libs/chair").split(" && "):
            args = shlex.split(part)
            assert args[0] == "pushlog"
            group, name, *rest = args[1:]
            # the command group loads its commands lazily: ask it, as click does
            cmd = cli.get_command(click.Context(cli), group)
            assert cmd is not None, group
            if name in getattr(cmd, "commands", {}):
                cmd = cmd.commands[name]  # type: ignore[attr-defined]
            else:
                rest = [name, *rest]
            cmd.make_context(args[1], list(rest))  # raises on an unknown option or value
            for flag in ("--configs", "--n"):
                if flag in args and args[args.index(flag) + 1] != "0":
                    assert int(args[args.index(flag) + 1]) in PRIMES, part


def test_build_library_and_plan_say_what_is_missing(library: Library, tmp_path: Path) -> None:
    """The notes name the gap and the fix with the library's own path; plan --json and
    build-library --json carry them; -q silences the notes only."""
    from pushlog.io.store.library import save_library

    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    assert [g.kind for g in library_gaps(library)] == ["few trials", "no nudge"]
    maps = Path(__file__).resolve().parent.parent / "datasets" / "maps"
    args = ["plan", "--library", str(lib_dir), "--map", str(maps / "empty_15x15.yaml")]
    args += ["--start", "7", "7", "0", "--goal", "9", "7", "0"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert "lacks what execution needs" in res.stderr and "or fewer trials" in res.stderr
    assert f"pushlog build-library --update {lib_dir} more_trials" in res.stderr
    quiet = CliRunner().invoke(cli, ["-q", *args])
    assert quiet.exit_code == 0 and "lacks" not in quiet.stderr
    as_json = CliRunner().invoke(cli, [*args, "--json"])
    assert "lacks" in as_json.stderr
    assert json.loads(as_json.stdout)["status"] == "EXACT"


@pytest.mark.parametrize("kind", ["few trials", "no nudge"])
def test_a_plan_file_records_the_gaps(library: Library, tmp_path: Path, kind: str) -> None:
    from pushlog.api import plan_to_file
    from pushlog.io.store.library import save_library
    from pushlog.io.store.plan import read_plan

    save_library(library, tmp_path / "lib")
    maps = Path(__file__).resolve().parent.parent / "datasets" / "maps"
    out = tmp_path / "plan.mcap"
    plan_to_file(
        tmp_path / "lib", maps / "empty_15x15.yaml", (7.0, 7.0, 0.0), (9.0, 7.0, 0.0), out=out
    )
    stored = read_plan(out)
    assert kind in [g["kind"] for g in stored.metadata["params"]["library_gaps"]]
