"""The Foxglove layout shows what pushlog writes, for every object and sensing mode."""

from __future__ import annotations

import json
from pathlib import Path

from pushlog.io import topics
from pushlog.io.store.plan import PLAN_APPROACH, PLAN_MARKERS, PLAN_TREE
from pushlog.models import OBJECTS
from pushlog.sim import sensing
from pushlog.sim.executor import EXPECTED_TOPIC, PLAN_PATH_TOPIC, SCENE_TOPIC

LAYOUT = Path(__file__).resolve().parents[1] / "foxglove" / "pushlog-layout.json"


def _panels(node: object) -> set[str]:
    if isinstance(node, str):
        return {node}
    assert isinstance(node, dict)
    return _panels(node["first"]) | _panels(node["second"])


def test_every_drawn_topic_is_in_the_3d_panel_and_every_panel_is_configured() -> None:
    layout = json.loads(LAYOUT.read_text())
    shown = set(layout["configById"]["3D!pushlog"]["topics"])
    drawn = {
        topics.MAP, topics.MARKERS, topics.ROBOT_POSE, PLAN_MARKERS, PLAN_APPROACH, PLAN_TREE,
        EXPECTED_TOPIC, SCENE_TOPIC, PLAN_PATH_TOPIC, sensing.AMCL_POSE, sensing.GROUND_TRUTH_ROBOT,
        sensing.DEPTH_TOPIC,
        *(f"/{name}/pose" for name in OBJECTS),
        *(sensing.ground_truth_topic(name) for name in OBJECTS),
    }  # fmt: skip
    assert drawn <= shown, sorted(drawn - shown)
    assert _panels(layout["layout"]) == set(layout["configById"])
    plotted = {
        p["value"].split(".")[0]
        for cfg in layout["configById"].values()
        for p in cfg.get("paths", [])
    }
    assert {
        "/pushlog/execute/d2",
        "/pushlog/plan",
        topics.CMD_VEL,
        topics.EVENTS,
        sensing.AMCL_POSE,
    } <= plotted
