"""The execution's modes as string enums: the same words everywhere, members in the code."""

from __future__ import annotations

import dataclasses
import json

import pytest

from pushlog.errors import ConfigError
from pushlog.execution.params import ExecuteParams
from pushlog.modes import Monitor, Planner, ReplanGoal, Sensing


@pytest.mark.parametrize(
    ("field", "word", "member"),
    [
        ("monitor", "chi2", Monitor.CHI2),
        ("planner", "baseline", Planner.BASELINE),
        ("sensing", "depth", Sensing.DEPTH),
        ("replan_goal", "relaxed", ReplanGoal.RELAXED),
    ],
)
def test_a_mode_given_as_its_word_is_held_as_its_member(
    field: str, word: str, member: object
) -> None:
    params = ExecuteParams(**{field: word})  # type: ignore[arg-type]
    assert getattr(params, field) is member
    again = dataclasses.replace(ExecuteParams(), **{field: word})
    assert getattr(again, field) is member
    # artifacts carry the word, as before the enums
    assert json.loads(json.dumps(dataclasses.asdict(params)))[field] == word


def test_a_mode_that_is_no_member_is_a_one_line_config_error() -> None:
    with pytest.raises(ConfigError, match=r"--replan-goal: replan_goal 'loose' is not one of"):
        ExecuteParams(replan_goal="loose")  # type: ignore[arg-type]


def test_the_defaults_are_members_with_the_documented_words() -> None:
    d = ExecuteParams()
    assert (d.monitor, d.planner, d.sensing, d.replan_goal) == (
        "predictive",
        "pushlog",
        "ideal",
        "strict",
    )
    assert all(
        type(v) in (Monitor, Planner, Sensing, ReplanGoal)
        for v in (d.monitor, d.planner, d.sensing, d.replan_goal)
    )
