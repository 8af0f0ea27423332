"""Pruning a library to the sequences that cover its motions (pushlog.library.select)."""

from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.cli import cli, main
from pushlog.errors import PushlogError
from pushlog.io.store.library import load_library, save_library
from pushlog.library.select import motion_distance, prune, select, spread
from pushlog.types import OutcomeStats
from pushlog.types.library import Library


def _cost(lib: Library, ids: tuple[int, ...]) -> float:
    """The facility-location cost of a subset, computed directly from its definition."""
    rho = float(np.hypot(*lib.object_footprint.T).max())
    by_id = {q.sequence_id: q for q in lib.kept}
    total = 0.0
    for t in lib.kept:
        moved = float(motion_distance(np.zeros(3), t.stats.mean, rho))
        size = max(moved, 0.2 + rho * np.pi / 9)  # a motion below the goal tolerance counts as it
        options = [moved / size]
        options += [
            (float(motion_distance(by_id[i].stats.mean, t.stats.mean, rho)) + spread(by_id[i], rho))
            / size
            for i in ids
        ]
        total += min(options)
    return total


def test_each_greedy_step_adds_the_sequence_that_lowers_the_cost_most(library: Library) -> None:
    sel = select(library, 4)
    assert len(set(sel.ids)) == 4 and set(sel.ids) <= {q.sequence_id for q in library.kept}
    assert list(sel.cost) == sorted(sel.cost, reverse=True) and sel.cost[0] < sel.cost_none
    for k in range(4):
        before = sel.ids[:k]
        best = min(
            (q.sequence_id for q in library.kept if q.sequence_id not in before),
            key=lambda i: _cost(library, (*before, i)),
        )
        assert _cost(library, (*before, sel.ids[k])) == pytest.approx(
            _cost(library, (*before, best))
        )
        assert sel.cost[k] == pytest.approx(_cost(library, sel.ids[: k + 1]))


def test_a_duplicate_motion_is_not_kept_twice(library: Library) -> None:
    a, b = library.kept[0], library.kept[1]
    twin = dataclasses.replace(b, stats=OutcomeStats(a.stats.n, a.stats.mean, a.stats.m2))
    lib = dataclasses.replace(
        library,
        sequences=tuple(twin if q.sequence_id == b.sequence_id else q for q in library.sequences),
    )
    ids = select(lib, len(lib.kept) - 1).ids
    assert not {a.sequence_id, b.sequence_id} <= set(ids)  # one of the twins is left out
    # and the best pair is as good as any pair, here where brute force is cheap
    pairs = itertools.combinations([q.sequence_id for q in lib.kept], 2)
    best = min(_cost(lib, p) for p in pairs)
    assert _cost(lib, select(lib, 2).ids) <= best + 0.05 * (select(lib, 2).cost_none - best)


def test_prune_keeps_ids_statistics_and_orders_batches(library: Library, tmp_path: Path) -> None:
    pruned, sel = prune(library, 3)
    assert [q.sequence_id for q in pruned.sequences] == list(sel.ids)
    by_id = {q.sequence_id: q for q in library.sequences}
    for k, q in enumerate(pruned.sequences):
        assert q.stats == by_id[q.sequence_id].stats and q.trials == by_id[q.sequence_id].trials
        assert q.batch == k // library.batch_size
    assert pruned.params["prune"]["from"] == library.content_id()
    save_library(pruned, tmp_path / "p")
    assert load_library(tmp_path / "p").content_id() == pruned.content_id()
    with pytest.raises(PushlogError, match="pass --max 1"):
        select(library, 0)


def test_cli_prune(library: Library, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    save_library(library, tmp_path / "lib")
    runner = CliRunner()
    args = ["library", "prune", str(tmp_path / "lib"), "--max", "2", "--out", str(tmp_path / "p")]
    r = runner.invoke(cli, [*args, "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert len(doc["kept"]) == 2 and doc["reliable"] == len(library.kept)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2 and "exists already" in capsys.readouterr().err
    empty = dataclasses.replace(
        library, sequences=tuple(dataclasses.replace(q, kept=False) for q in library.sequences)
    )
    save_library(empty, tmp_path / "none")
    none = ["library", "prune", str(tmp_path / "none"), "--max", "2", "--out", str(tmp_path / "q")]
    with pytest.raises(SystemExit) as exc:
        main(none)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "no reliable sequence" in err and err.count("\n") == 1
    assert not (tmp_path / "q").exists()
