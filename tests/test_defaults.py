"""Every command-line default equals the default of the API parameter it sets.

The options of `plan`, `execute`, `build-library` and `record` take their defaults from
their dataclass fields (`pushlog.cli._shared.defaults_from`; the dataclasses live in light
modules, `*/params.py`, so that the CLI reads them without numba or pybullet); `ingest` and
`evaluate` still state theirs. This test walks those commands and fails on any option that
disagrees with the field it sets, so that `pushlog <command>` and a Python user of
`pushlog.api` get the same run.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import click
import pytest

from pushlog.apps.params import EvaluateParams
from pushlog.cli import cli
from pushlog.execution import EXECUTE_IMPROVE, EXECUTE_RISK_WEIGHT
from pushlog.execution.params import ExecuteParams
from pushlog.library.build import BuildParams
from pushlog.planning.params import PlanParams
from pushlog.sim.params import RecordParams
from pushlog.stages.params import ReliabilityParams, ResampleParams

# an option's name where it differs from its field's, per command
ALIASES = {
    "plan": {"time_limit": "time_limit_s"},
    "execute": {"max_sim_time": "max_sim_s"},
}
# what each command's options set: the dataclass instances with the API's defaults
TARGETS: dict[str, list[object]] = {
    "plan": [PlanParams()],
    # execute plans and replans in the anytime mode (api.execute_plan's default)
    "execute": [
        ExecuteParams(),
        PlanParams(improve=EXECUTE_IMPROVE, risk_weight=EXECUTE_RISK_WEIGHT),
    ],
    "build-library": [ReliabilityParams(), BuildParams()],
    "record": [RecordParams()],
    "ingest": [ResampleParams()],
    "evaluate": [EvaluateParams()],
}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(float(a), float(b), rel_tol=1e-12)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _mismatches(command: str, cmd: click.Command) -> tuple[int, list[tuple[str, Any, Any]]]:
    """Return how many options were compared and those whose default differs."""
    checked, wrong = 0, []
    for param in cmd.params:
        if not isinstance(param, click.Option) or param.name is None:
            continue
        name = ALIASES.get(command, {}).get(param.name, param.name)
        default = param.default
        if param.is_flag and not isinstance(default, bool):
            default = False  # a flag not given is off
        for target in TARGETS[command]:
            if name in {f.name for f in dataclasses.fields(target)}:  # type: ignore[arg-type]
                checked += 1
                if not _same(default, getattr(target, name)):
                    wrong.append((param.name, default, getattr(target, name)))
    return checked, wrong


@pytest.mark.parametrize("command", sorted(TARGETS))
def test_option_defaults_equal_the_apis(command: str) -> None:
    checked, wrong = _mismatches(command, cli.commands[command])
    assert checked >= (1 if command == "ingest" else 3), f"{command}: too few options matched"
    assert wrong == []


def test_record_noise_is_the_recorders() -> None:
    (noise,) = [p for p in cli.commands["record"].params if p.name == "noise"]
    assert _same(noise.default, (RecordParams().noise_xy, RecordParams().noise_yaw_deg))


def test_a_drifted_default_is_caught() -> None:
    """The check itself: a copy of `plan` whose --zeta says 2.5 fails it."""
    import copy

    cmd = copy.deepcopy(cli.commands["plan"])
    (zeta,) = [p for p in cmd.params if p.name == "zeta"]
    zeta.default = 2.5
    assert _mismatches("plan", cmd)[1] == [("zeta", 2.5, 3.0)]


def test_a_plans_recorded_parameters_read_back_as_they_were() -> None:
    """The re-test of a step uses the plan's own ζ, execution noise and clearance: read back
    from the plan's JSON record, a field it lacks takes the dataclass's default."""
    import json
    from dataclasses import asdict

    asked = PlanParams(zeta=2.0, clearance=0.05, extra_std=(0.01, 0.02, 0.03), improve=300)
    record = json.loads(json.dumps(asdict(asked)))
    assert PlanParams.from_record(record) == asked
    assert PlanParams.from_record({"zeta": 1.5, "from_a_later_release": 1}) == PlanParams(zeta=1.5)
    assert PlanParams.from_record(None) is None
    assert PlanParams.from_record([1, 2]) is None


# bound options whose command words their help for itself (the field's is plan's wording)
OWN_HELP = {("execute", "improve"), ("execute", "risk_weight")}
# the parameters each command binds its options to (pushlog.cli._options.defaults_from)
BOUND: dict[str, list[object]] = {
    "plan": [PlanParams()],
    "execute": TARGETS["execute"],
    "build-library": [ReliabilityParams()],
    "record": [RecordParams()],
    "ingest": [ResampleParams()],
    "evaluate": [EvaluateParams()],
}


@pytest.mark.parametrize("command", sorted(BOUND))
def test_a_bound_options_help_is_its_fields(command: str) -> None:
    """The help of every option bound to a parameter field is written once, on the field
    (``metadata["help"]``), and shown by ``--help``; only OWN_HELP words its own."""
    shown = 0
    for param in cli.commands[command].params:
        if not isinstance(param, click.Option) or param.name is None:
            continue
        name = ALIASES.get(command, {}).get(param.name, param.name)
        for target in BOUND[command]:
            fields = {f.name: f for f in dataclasses.fields(target)}  # type: ignore[arg-type]
            if name in fields:
                text = fields[name].metadata.get("help")
                assert text, f"{type(target).__name__}.{name} has no help text"
                if (command, name) in OWN_HELP:
                    assert param.help and param.help != text
                else:
                    assert param.help == text
                    shown += 1
                break
    assert shown >= (1 if command == "ingest" else 4)
    assert (
        cli.commands[command].get_help(click.Context(cli.commands[command])).count("[default:")
        >= shown
    )
