"""Limits and validation of every file pushlog reads: one clean error, never a traceback.

Each limit is exceeded once by a small file (an alias bomb, a huge size, a PGM header that
claims 10¹⁰ pixels) and must fail by count before anything large is allocated; a property
test throws random YAML documents at each file kind.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, given, settings

from pushlog.apps.bench import load_suite, plan_params, suite_scenes
from pushlog.apps.pipeline import load_pipeline, run_pipeline
from pushlog.errors import ConfigError, PushlogError
from pushlog.io.maps import load_world
from pushlog.io.topicmap import load_topic_map
from pushlog.limits import parse_yaml
from pushlog.sim.configurations import load_demonstration

BOMB = """\
a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]
d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]
e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]
f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]
g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f, *f]
"""


@contextlib.contextmanager
def env(**values: str) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("where", ["size: *g", "obstacles: *g", "objects: [*g]"])
def test_an_alias_bomb_is_refused_by_count(tmp_path: Path, where: str) -> None:
    scene = _write(tmp_path, "s.yaml", BOMB + where + "\n")
    with pytest.raises(ConfigError, match=r"more than the limit of 1000000 YAML values") as err:
        load_world(scene)
    assert "PUSHLOG_MAX_YAML_NODES=" in str(err.value)
    assert len(str(err.value)) < 400


def test_deep_nesting_is_refused(tmp_path: Path) -> None:
    scene = _write(tmp_path, "s.yaml", "size: " + "[" * 200 + "]" * 200 + "\n")
    with pytest.raises(ConfigError, match=r"levels of YAML nesting.*PUSHLOG_MAX_YAML_DEPTH"):
        load_world(scene)
    very = _write(tmp_path, "v.yaml", "size: " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ConfigError, match="nest"):
        load_world(very)


def test_a_file_over_the_size_limit_is_not_read(tmp_path: Path) -> None:
    scene = _write(tmp_path, "s.yaml", "size: [5, 5]\n" + "# padding\n" * 200)
    with env(PUSHLOG_MAX_FILE_BYTES="1000"):
        with pytest.raises(ConfigError, match=r"size is 2013, more than the limit of 1000 bytes"):
            load_world(scene)
        _write(tmp_path, "s.yaml", "size: [5, 5]\n")
        assert load_world(scene).width == 5.0
    with (
        env(PUSHLOG_MAX_FILE_BYTES="lots"),
        pytest.raises(ConfigError, match="PUSHLOG_MAX_FILE_BYTES: must be a positive integer"),
    ):
        load_world(scene)


def test_the_raster_limit_is_checked_before_allocating(tmp_path: Path) -> None:
    huge = _write(tmp_path, "h.yaml", "size: [1.0e6, 1]\n")
    with pytest.raises(ConfigError, match=r"raster is 2\.5e\+09, more than the limit of 16000000"):
        load_world(huge)
    for size in ("[1.0e308, 1.0e308]", "[.inf, 1]", "[.nan, 1]", "[-1, 1]", "[0, 1]"):
        _write(tmp_path, "h.yaml", f"size: {size}\n")
        with pytest.raises(ConfigError):
            load_world(huge)
    small = _write(tmp_path, "small.yaml", "size: [1, 1]\n")  # 50 × 50 cells at 2 cm
    with (
        env(PUSHLOG_MAX_MAP_CELLS="2499"),
        pytest.raises(ConfigError, match="PUSHLOG_MAX_MAP_CELLS=4998"),
    ):
        load_world(small)
    with env(PUSHLOG_MAX_MAP_CELLS="2500"):
        assert load_world(small).grid.occupied.shape == (50, 50)


def test_the_obstacle_limit(tmp_path: Path) -> None:
    circles = "".join(f"- circle: {{center: [{k % 9 + 0.5}, 1], radius: 0.1}}\n" for k in range(4))
    scene = _write(tmp_path, "s.yaml", "size: [10, 2]\nobstacles:\n" + circles)
    with (
        env(PUSHLOG_MAX_OBSTACLES="3"),
        pytest.raises(ConfigError, match="4, more than the limit of 3 obstacles"),
    ):
        load_world(scene)
    assert len(load_world(scene).obstacles) == 4


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("obstacles: 5", "obstacles: expected a list"),
        ("objects: 5", "objects: expected a list"),
        ("obstacles: [{box: 5}]", r"obstacles\[0\]\.box: expected a mapping"),
        ("obstacles: [{box: {center: [1, 1], size: [1, .nan]}}]", "non-finite"),
        ("obstacles: [{circle: {center: [1], radius: 1}}]", "expected 2 numbers"),
        ("objects: [{type: chair, pose: [1, 1]}]", "expected 3 numbers"),
        ("objects: [{type: [x], pose: [1, 1, 0]}]", "unknown type"),
    ],
)
def test_malformed_scenes_are_one_line_errors(tmp_path: Path, body: str, message: str) -> None:
    scene = _write(tmp_path, "s.yaml", f"size: [5, 5]\n{body}\n")
    with pytest.raises(ConfigError, match=message) as err:
        load_world(scene)
    assert "\n" not in str(err.value)


def _ros_map(tmp_path: Path, fields: str, image: bytes) -> Path:
    (tmp_path / "m.pgm").write_bytes(image)
    return _write(tmp_path, "m.yaml", f"image: m.pgm\n{fields}\n")


PGM = b"P5\n4 3\n255\n" + bytes([254] * 12)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ("resolution: 0.05\norigin: [0, 0]", "origin .* is not 3 finite numbers"),
        ("resolution: .nan\norigin: [0, 0, 0]", r"resolution nan m is not in \(0, 10\]"),
        ("resolution: .inf\norigin: [0, 0, 0]", "resolution inf m"),
        ("resolution: 1.0e9\norigin: [0, 0, 0]", "resolution 1000000000.0 m"),
        ("resolution: 0\norigin: [0, 0, 0]", "resolution 0.0 m"),
        ("resolution: 0.05\norigin: [0, .nan, 0]", "not 3 finite numbers"),
        ("resolution: 0.05\norigin: 5", "not a map_server map"),
        ("resolution: true\norigin: [0, 0, 0]", "resolution: True is not a number"),
        ("resolution: 5 cm\norigin: [0, 0, 0]", "resolution: '5 cm' is not a number"),
        ("resolution: [0.05]\norigin: [0, 0, 0]", "resolution: .* is not a number"),
        ("resolution: 0.05\norigin: [0, 1e400, 0]", "origin: .* not a number|too large|finite"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nmode: 7", "mode 7 is not one of trinary"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nnegate: 2", "negate 2 is not 0 or 1"),
        ("resolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: .nan", "not 0 <= free < occ"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.9", "free_thresh 0.9 and occ"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: -0.1", "not 0 <= free"),
        ("resolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 1.5", "not 0 <= free"),
        ("origin: [0, 0, 0]", "no 'resolution'"),
    ],
)
def test_malformed_ros_maps(tmp_path: Path, fields: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_world(_ros_map(tmp_path, fields, PGM))


def test_a_map_image_claiming_ten_billion_pixels_is_not_decoded(tmp_path: Path) -> None:
    header = b"P5\n100000 100000\n255\n" + bytes(100)
    m = _ros_map(tmp_path, "resolution: 0.05\norigin: [0, 0, 0]", header)
    with pytest.raises(ConfigError, match=r"m\.pgm' is larger, more than the limit of 16000000"):
        load_world(m)
    with (  # Pillow's warning band, between the limit and twice it: pushlog's check
        env(PUSHLOG_MAX_MAP_CELLS="10"),
        pytest.raises(ConfigError, match=r"map image is 12, more than the limit of 10"),
    ):
        load_world(_ros_map(tmp_path, "resolution: 0.05\norigin: [0, 0, 0]", PGM))
    assert load_world(_ros_map(tmp_path, "resolution: 0.05\norigin: [0, 0, 0]", PGM)).width == 0.2


@pytest.mark.parametrize(
    ("stage", "message"),
    [
        ("{name: a, run: [info, x], out: o, deps: 5}", r"deps must be a list of str"),
        ("{name: a, run: [info, x], out: o, ok_codes: [x]}", "ok_codes must be a list of int"),
        ("{name: a, run: [info, x], out: o, ok_codes: [true]}", "ok_codes must be a list of int"),
        ("{name: a, run: 5, out: o}", "run must be a list"),
        ("{name: a, run: [info], out: o, force: 'no'}", "force must be true or false"),
        ("{name: a, run: [run, p.yaml], out: o}", "runs a pipeline"),
        ("{name: a, run: [-q, run, p.yaml], out: o}", "runs a pipeline"),
        ("{name: a, run: [-v, demo], out: o}", "runs a pipeline"),
    ],
)
def test_malformed_pipelines(tmp_path: Path, stage: str, message: str) -> None:
    p = _write(tmp_path, "p.yaml", f"stages:\n  - {stage}\n")
    with pytest.raises(ConfigError, match=message):
        load_pipeline(p)


def test_well_formed_ros_map_fields_still_load(tmp_path: Path) -> None:
    for extra in ("", "negate: 1", "negate: false", "mode: scale", "mode: raw"):
        fields = f"resolution: 0.05\norigin: [0, 0, 0]\n{extra}"
        assert load_world(_ros_map(tmp_path, fields, PGM)).width == pytest.approx(0.2)


def test_a_pipeline_variable_cannot_add_an_option(tmp_path: Path) -> None:
    p = _write(
        tmp_path,
        "p.yaml",
        "vars:\n  logs: [a.mcap]\n  n: '3'\nstages:\n"
        "  - {name: i, run: [info, '{logs}', --max, '{n}'], out: o}\n",
    )
    assert load_pipeline(p, overrides={"logs": ["a.mcap", "b.mcap"], "n": "-1"})[0].run == (
        "info", "a.mcap", "b.mcap", "--max", "-1",
    )  # fmt: skip
    for bad in ({"logs": ["a.mcap", "--out", "/elsewhere"]}, {"n": "--force"}):
        with pytest.raises(ConfigError, match="reads as an option"):
            load_pipeline(p, overrides=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "directory"])
def test_a_special_file_is_refused_not_read(tmp_path: Path, special: str) -> None:
    if special == "fifo":
        path = tmp_path / "f.yaml"
        os.mkfifo(path)  # no writer: opening it for reading would wait for ever
    elif special == "directory":
        path = tmp_path / "d.yaml"
        path.mkdir()
    else:
        path = Path(special)
    kind = {"/dev/zero": "a character device", "fifo": "a pipe", "directory": "a directory"}
    with pytest.raises(ConfigError, match=f"is {kind[special]}"):
        load_world(path)
    with pytest.raises(ConfigError, match=f"is {kind[special]}"):
        load_pipeline(path)
    if special == "directory":
        return  # a directory is a fine dependency (a trials dataset): its files are hashed
    stage = f"  - {{name: a, run: [info, x], out: o, deps: ['{path}']}}\n"
    stages = load_pipeline(_write(tmp_path, "p.yaml", f"stages:\n{stage}"))
    with pytest.raises(ConfigError, match="not a file"):
        run_pipeline(stages, lambda _: 0, lambda _: None)


def test_a_damaged_stage_stamp_reruns_the_stage(tmp_path: Path) -> None:
    out = tmp_path / "o.txt"
    p = _write(tmp_path, "p.yaml", f"stages:\n  - {{name: a, run: [x], out: {out}}}\n")
    ran: list[list[str]] = []

    def runner(args: list[str]) -> int:
        ran.append(args)
        out.write_text("made")
        return 0

    run_pipeline(load_pipeline(p), runner, lambda _: None)
    assert run_pipeline(load_pipeline(p), runner, lambda _: None)["skipped"] == ["a"]
    (tmp_path / ".o.txt.pushlog-stage.json").write_text('{"key": [1, {"deep": ')
    assert run_pipeline(load_pipeline(p), runner, lambda _: None)["ran"] == ["a"]
    assert len(ran) == 2


# ---------------------------------------------------------------------------------------
# Random documents: each kind's reader returns an object or raises one clean PushlogError.

_WORDS = [
    "size", "obstacles", "objects", "box", "circle", "polygon", "center", "radius", "points",
    "yaw", "type", "pose", "chair", "image", "resolution", "origin", "negate", "mode",
    "free_thresh", "topics", "frame", "robot", "object", "command", "events", "tf", "topic",
    "name", "stages", "run", "out", "deps", "ok_codes", "force", "vars", "profiles", "scenes",
    "file", "generate", "office", "seed", "density", "parked", "library", "plan", "zeta",
    "clearance", "tasks", "commands", "robot_in_object", "map", "base_link", "planners",
]  # fmt: skip
_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(_WORDS),
    st.text(max_size=12),
)
_DOCS = st.recursive(
    _SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5),
        st.dictionaries(st.sampled_from(_WORDS), inner, max_size=5),
    ),
    max_leaves=30,
)


def _suite(path: Path) -> object:
    suite = load_suite(path)
    plan_params(suite)
    return suite_scenes(suite)


READERS: dict[str, Callable[[Path], object]] = {
    "scene": load_world,
    "topic map": load_topic_map,
    "pipeline": load_pipeline,
    "suite": _suite,
    "demonstration": lambda p: load_demonstration(p, 0),
}


@pytest.mark.parametrize("kind", sorted(READERS))
@settings(
    max_examples=int(os.environ.get("PUSHLOG_FUZZ_CASES", "60")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(doc=_DOCS)
def test_random_documents_give_an_object_or_one_clean_error(
    tmp_path: Path, kind: str, doc: Any
) -> None:
    import yaml

    path = tmp_path / f"{kind.replace(' ', '_')}.yaml"
    path.write_text(yaml.safe_dump(doc))
    message = ""
    with env(PUSHLOG_MAX_MAP_CELLS="200000"):  # a random 100 m scene would take seconds
        try:
            READERS[kind](path)
        except PushlogError as err:
            message = str(err)
    assert "\n" not in message


def test_parse_yaml_names_the_file_in_one_line() -> None:
    with pytest.raises(ConfigError, match=r"^x\.yaml: the scene is not valid YAML .*; fix it$"):
        parse_yaml("size: [5, 5\nobstacles: [\n", "x.yaml", "the scene", "fix it")


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("robot_in_object: [-0.6, 0, 0]\ncommands: [[true, 0, 0]]", "True is not a number"),
        ("robot_in_object: [-0.6, 0, 0]\ncommands: [[1.0e6, 0, 0]]", "commands beyond the robot"),
        ("robot_in_object: [-0.6, 0, 0]\ncommands: [[0.3, 0, 9]]", "9 rad/s"),
        ("robot_in_object: [1e300, 0, 0]\ncommands: [[0.3, 0, 0]]", "within 5 m of the object"),
        (f"robot_in_object: [{10**400}, 0, 0]\ncommands: [[0.3, 0, 0]]", "too large"),
        ("robot_in_object: [-0.6, 0, 0]\ncommands: [[0.3, 0, 0]]\n", ""),  # a good one
    ],
)
def test_demonstrations_beyond_the_robot_are_refused(
    tmp_path: Path, body: str, message: str
) -> None:
    p = _write(tmp_path, "demo.yaml", body)
    if not message:
        assert load_demonstration(p, 0).commands == ((0.3, 0.0, 0.0),)
        return
    with pytest.raises(ConfigError, match=message):
        load_demonstration(p, 0)


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("{robot_in_object: [-0.6, 0, 0], duration_s: true, speed: 0.3}", "True is not a number"),
        ("{robot_in_object: [-0.6, 0, 0], duration_s: 2, speed: 1.0e6}", "out of range"),
        ("{robot_in_object: [1.0e300, 0, 0], duration_s: 2, speed: 0.3}", "out of range"),
        ("{robot_in_object: [-0.6, 0, false], duration_s: 2, speed: 0.3}", "not a number"),
    ],
)
def test_listed_configurations_beyond_the_robot_are_refused(
    tmp_path: Path, entry: str, message: str
) -> None:
    from pushlog.sim.configurations import load_configurations

    p = _write(tmp_path, "c.yaml", f"configurations:\n  - {entry}\n")
    with pytest.raises(ConfigError, match=message):
        load_configurations([p], 0)
    good = _write(tmp_path, "g.yaml", "configurations: [{robot_in_object: [-0.6, 0, 0], "
                  "duration_s: 2, speed: 0.3}]\n")  # fmt: skip
    assert load_configurations([good], 0)[0].speed == 0.3
