"""The CLI through click's CliRunner and through main() (error translation)."""

from __future__ import annotations

import json
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from pushlog.cli import cli, main
from pushlog.types.library import Library
from tests.conftest import SAMPLES


def test_version() -> None:
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0
    assert "pushlog" in result.output


def test_info_tables_on_every_sample() -> None:
    logs = sorted(str(p) for p in SAMPLES.iterdir())
    result = CliRunner().invoke(cli, ["info", *logs])
    assert result.exit_code == 0, result.output
    assert "tf2_msgs/msg/TFMessage" in result.output
    assert "foxglove.FrameTransforms" in result.output
    assert "trials: 3" in result.output


def test_info_json_reports_roles_and_trials() -> None:
    result = CliRunner().invoke(cli, ["info", "--json", str(SAMPLES / "chair_pushes.bag")])
    assert result.exit_code == 0
    doc = json.loads(result.output)
    log = doc["logs"][0]
    assert log["format"] == "ros1"
    roles = {r["role"]: r for r in log["roles"]}
    assert roles["robot"]["resolved"] and roles["robot"]["samples"] == 536
    assert [t["configuration"] for t in log["trials"]] == [0, 1, 2]
    assert {e["child"] for e in log["tf"]} == {"base_link", "chair"}
    assert log["metadata"]["pushlog"]["object"] == "chair"


def test_info_reports_unresolved_role_with_reason() -> None:
    result = CliRunner().invoke(
        cli, ["info", "--json", "--object", "trolley", str(SAMPLES / "chair_pushes.mcap")]
    )
    doc = json.loads(result.output)
    roles = {r["role"]: r for r in doc["logs"][0]["roles"]}
    assert not roles["object"]["resolved"]
    assert "no transform chain from 'map' to 'trolley'" in roles["object"]["detail"]


def test_info_with_pipeline_file(tmp_path: Path) -> None:
    tm = tmp_path / "tm.yaml"
    tm.write_text(
        "topics:\n  robot: {topic: /robot/pose}\n  object: {name: chair, topic: /chair/pose}\n  command: {topic: /cmd_vel}\n"
    )
    result = CliRunner().invoke(
        cli, ["info", "--json", "--pipeline", str(tm), str(SAMPLES / "chair_pushes_ros2")]
    )
    roles = {r["role"]: r for r in json.loads(result.output)["logs"][0]["roles"]}
    assert roles["object"]["resolved"] and roles["object"]["source"] == "topic /chair/pose"


def test_info_glob_and_directory(tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["info", "--json", str(SAMPLES / "*.bag")])
    assert result.exit_code == 0
    assert len(json.loads(result.output)["logs"]) == 2


def test_errors_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    with pytest.raises(SystemExit) as exc:
        main(["info", str(bad)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("pushlog: error: ") and "bad.mcap" in err and "--salvage" in err
    assert "Traceback" not in err


def test_salvage_flag(tmp_path: Path) -> None:
    data = (SAMPLES / "chair_pushes.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 3 // 4])
    result = CliRunner().invoke(cli, ["info", "--json", "--salvage", str(cut)])
    assert result.exit_code == 0, result.output
    salvage = json.loads(result.output)["logs"][0]["salvage"]
    assert salvage["truncated"] and salvage["recovered_messages"] > 0


def test_bad_topic_map_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tm = tmp_path / "tm.yaml"
    tm.write_text("robot: {tf: [map]}\n")
    with pytest.raises(SystemExit) as exc:
        main(["info", "--pipeline", str(tm), str(SAMPLES / "chair_pushes.mcap")])
    assert exc.value.code == 2
    assert "robot.tf: expected [parent, child]" in capsys.readouterr().err


def test_tf_parent_must_be_world_frame(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tm = tmp_path / "tm.yaml"
    tm.write_text("frame: map\nrobot: {tf: [odom, base_link]}\n")
    with pytest.raises(SystemExit):
        main(["info", "--pipeline", str(tm), str(SAMPLES / "chair_pushes.mcap")])
    assert "parent 'odom' is not the world frame 'map'" in capsys.readouterr().err


@pytest.mark.sim
def test_demo_quick_runs_end_to_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # no checkout here: the demo's inputs come from the package
    out = Path("demo")
    result = CliRunner().invoke(cli, ["demo", "--quick", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert (out / "chair.mcap").is_file()
    assert (out / "trials" / "frames.parquet").is_file()
    assert (out / "libs" / "chair" / "manifest.json").is_file()
    assert (out / "library.png").read_bytes()[:4] == b"\x89PNG"
    _every_layout_panel_has_data(out / "plan.mcap", out / "run.mcap")
    again = CliRunner().invoke(cli, ["demo", "--quick", "--out", str(out)])
    assert again.exit_code != 0  # never overwrites silently


def _layout_paths() -> list[tuple[str, str, str]]:
    """Return (panel, topic, field path) of every message path the Foxglove layout plots."""
    import re

    import pushlog

    layout = json.loads(
        (Path(pushlog.__file__).parent / "data" / "foxglove" / "pushlog-layout.json").read_text()
    )
    out = []
    for panel, cfg in layout["configById"].items():
        values = [p["value"] for p in cfg.get("paths", [])]
        values += [cfg["topicPath"]] if "topicPath" in cfg else []
        for value in values:
            m = re.fullmatch(r"(/[A-Za-z0-9_/]+)(.*)", value)
            assert m, (panel, value)
            out.append((panel, m.group(1), m.group(2)))
    return out


def _every_layout_panel_has_data(plan: Path, run: Path) -> None:
    """Every panel shows data on the execution log (each path that it has resolves on that
    topic's first message), the plan panel on the plan file too; the d² panel plots each
    push's own threshold, not a fixed number. The camera-only panel's topics are the ones
    `execute --sensing` writes."""
    import re

    from rosbags.highlevel import AnyReader

    from pushlog.io.typestores import ros2_typestore
    from pushlog.sim.executor import THRESHOLD_TOPIC
    from pushlog.sim.sensing import AMCL_POSE, GROUND_TRUTH_ROBOT

    def first_messages(log: Path) -> dict[str, object]:
        first: dict[str, object] = {}
        with AnyReader([log], default_typestore=ros2_typestore()) as reader:
            for conn, _t, raw in reader.messages():
                if conn.topic not in first:
                    first[conn.topic] = reader.deserialize(raw, conn.msgtype)
        return first

    def shown(first: dict[str, object], topic: str, field: str) -> bool:
        if topic not in first:
            return False
        value = first[topic]
        for name, index in re.findall(r"\.([A-Za-z_]+)(?:\[(\d+)\])?", field):
            value = getattr(value, name)
            if index:
                value = value[int(index)]  # type: ignore[index]
        return value is not None

    paths = _layout_paths()
    on_run, on_plan = first_messages(run), first_messages(plan)
    for panel in sorted({p for p, _, _ in paths}):
        mine = [(t, f) for p, t, f in paths if p == panel]
        if {t for t, _ in mine} <= {AMCL_POSE, GROUND_TRUTH_ROBOT}:
            continue
        assert any(shown(on_run, t, f) for t, f in mine), f"panel {panel} is empty on {run.name}"
    assert any(shown(on_plan, t, f) for p, t, f in paths if p == "Plot!plan")
    d2 = [(t, f) for p, t, f in paths if p == "Plot!d2"]
    assert (THRESHOLD_TOPIC, ".data") in d2 and shown(on_run, THRESHOLD_TOPIC, ".data")


def test_run_pipeline_redoes_only_what_changed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import shutil

    log = tmp_path / "s.mcap"
    shutil.copy(SAMPLES / "chair_pushes.mcap", log)
    tm = tmp_path / "tm.yaml"
    tm.write_text("topics:\n  robot: {tf: [map, base_link]}\n")
    pipe = tmp_path / "p.yaml"
    pipe.write_text(
        "stages:\n"
        f"  - {{name: ingest, deps: [{log}, {tm}], run: [ingest, {log}, --pipeline, {tm}, --out, '{{out}}'], out: {tmp_path / 'trials'}}}\n"
        f"  - {{name: plot-free, deps: [{tmp_path / 'trials'}], run: [info, {log}], out: {log}, force: false}}\n"
    )
    main(["run", str(pipe)])
    first = capsys.readouterr().err
    assert "running ingest" in first and "running plot-free" in first
    main(["run", str(pipe)])
    second = capsys.readouterr().err
    assert (
        "skipped ingest" in second and "skipped plot-free" in second and "ran 0 stage(s)" in second
    )
    tm.write_text("topics:\n  robot: {tf: [map, base_link]}\n  command: {topic: /cmd_vel}\n")
    main(["run", str(pipe)])
    third = capsys.readouterr().err
    assert "running ingest" in third  # its topic map changed
    assert "skipped plot-free" in third  # the trials it depends on came out the same


def _commands(group: click.Group, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out: list[tuple[str, ...]] = []
    ctx = click.Context(group)
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        assert command is not None, name
        if isinstance(command, click.Group):
            out += _commands(command, (*prefix, name))
        else:
            out.append((*prefix, name))
    return out


@pytest.mark.parametrize("command", _commands(cli), ids=" ".join)
def test_help_shows_examples_verbatim(command: tuple[str, ...]) -> None:
    """Every command and subcommand, found from the CLI itself (a new one is checked too)."""
    result = CliRunner().invoke(cli, [*command, "--help"])
    assert result.exit_code == 0
    assert "Examples:\n    pushlog " in result.output
    assert "\\b" not in result.output


def test_pipeline_variables_profiles_and_their_errors(tmp_path: Path) -> None:
    from pushlog.apps.pipeline import load_pipeline
    from pushlog.errors import ConfigError

    pipe = tmp_path / "p.yaml"
    pipe.write_text(
        "vars: {dir: out, start: [1, 2, 0]}\n"
        "profiles: {far: {start: [7, 8, 1.5]}}\n"
        "stages:\n"
        "  - {name: plan, run: [plan, --start, '{start}', --out, '{out}'], out: '{dir}/p.mcap'}\n"
        "  - {name: show, run: [library, show, '{dir}/lib']}\n"
    )
    plan, show = load_pipeline(pipe)
    assert plan.run == ("plan", "--start", "1", "2", "0", "--out", "out/p.mcap")
    assert plan.out == Path("out/p.mcap") and show.out is None
    far = load_pipeline(pipe, profile="far", overrides={"dir": "x"})[0]
    assert far.run[2:5] == ("7", "8", "1.5") and far.out == Path("x/p.mcap")
    with pytest.raises(ConfigError, match="no profile 'near'"):
        load_pipeline(pipe, profile="near")
    pipe.write_text("stages:\n  - {name: a, run: [info, '{nope}'], out: o}\n")
    with pytest.raises(ConfigError, match="unknown variable"):
        load_pipeline(pipe)


def test_hostile_text_in_a_log_is_printed_not_interpreted(tmp_path: Path) -> None:
    """Rich markup and terminal escapes in topic names and metadata reach no terminal."""
    from mcap.writer import Writer

    path = tmp_path / "hostile.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="test")
        sid = w.register_schema(name="x[/red]", encoding="jsonschema", data=b"{}")
        ch = w.register_channel(
            topic="/a[/red]\x1b[31m[bold]", message_encoding="json", schema_id=sid
        )
        w.add_message(ch, log_time=1, data=b"{}", publish_time=1)
        w.add_metadata("pushlog.record[/]", {"object": "[/bold]\x1b]0;pwned\x07"})
        w.finish()
    result = CliRunner().invoke(cli, ["info", str(path)])
    assert result.exit_code == 0, result.output
    assert "\x1b" not in result.output and "\x07" not in result.output
    assert "/a[/red]\\x1b[31m[bold]" in result.output  # shown as it is, escapes visible
    assert "[/bold]" in result.output


PLAN = ["plan", "--library", "l", "--map", "m", "--start", "0", "0", "0", "--goal", "1", "1", "0"]


@pytest.mark.parametrize(
    ("args", "option"),
    [
        ([*PLAN, "--node-cap", "0"], "--node-cap"),
        ([*PLAN, "--seed", "-1"], "--seed"),
        (["ingest", "x.mcap", "--out", "t", "--rate", "0"], "--rate"),
        (["ingest", "x.mcap", "--out", "t", "--rate", "1e6"], "--rate"),
        (["execute", "p.mcap", "--max-pushes", "0"], "--max-pushes"),
        (["build-library", "t", "--out", "l", "--keyframe-every", "0"], "--keyframe-every"),
        (["build-library", "t", "--out", "l", "--batch-size", "0"], "--batch-size"),
        (["build-library", "t", "--out", "l", "--min-trials", "1"], "--min-trials"),
        (["build-library", "t", "--out", "l", "--max-std-xy", "nan"], "--max-std-xy"),
        ([*PLAN, "--time-limit", "-1"], "--time-limit"),
        ([*PLAN, "--time-limit", "nan"], "--time-limit"),
        ([*PLAN, "--zeta", "nan"], "--zeta"),
        ([*PLAN, "--goal-bias", "1.5"], "--goal-bias"),
    ],
)
def test_numbers_out_of_range_are_refused_before_any_work(args: list[str], option: str) -> None:
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2
    assert f"Invalid value for '{option}'" in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_scene_writes_a_scene_the_planner_reads(tmp_path: Path) -> None:
    from pushlog.io.maps import load_world
    from pushlog.planning.scenes import SceneSpec, generated_world

    out, png = tmp_path / "ward-2.yaml", tmp_path / "ward-2.png"
    args = ["scene", "ward", "--seed", "2", "--out", str(out), "--png", str(png)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    world = load_world(out)
    same = generated_world(SceneSpec("ward", 2))  # the suite's {generate: ward, seed: 2}
    assert (world.grid.occupied == same.grid.occupied).all()
    assert CliRunner().invoke(cli, args).exit_code != 0  # exists: refused without --force


def test_the_cli_starts_without_the_heavy_libraries() -> None:
    """`pushlog --help` must not pay for numpy, rich, mcap, shapely … (start-up ≤ 0.4 s)."""
    import subprocess
    import sys

    heavy = ("numpy", "rich", "mcap", "rosbags", "shapely", "pyarrow", "pybullet", "ompl", "yaml")
    code = f"import sys, pushlog.cli\nprint(' '.join(m for m in {heavy!r} if m in sys.modules))\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == []


def test_each_command_is_looked_up_in_the_module_that_defines_it() -> None:
    """The lazy group's table against the commands the modules of pushlog.cli register
    when all are imported: none missing, none extra, each in its own module."""
    import importlib

    from pushlog.cli import _shared

    here = Path(_shared.__file__).parent
    for path in sorted(here.glob("[a-z]*.py")):
        importlib.import_module(f"pushlog.cli.{path.stem}")
    defined = {
        name: command.callback.__module__.rsplit(".", 1)[1]
        for name, command in cli.commands.items()
        if command.callback is not None
    }
    assert defined == _shared.COMMANDS
    assert len(defined) == len(cli.commands)


def test_a_command_imports_its_own_module_only() -> None:
    """`pushlog plan` does not import the other commands' modules (bench's alone pulled in
    importlib.metadata, zipfile and sockets)."""
    import subprocess
    import sys

    code = (
        "import sys\nfrom pushlog.cli import main\n"
        "try:\n    main(['plan', '--help'])\nexcept SystemExit:\n    pass\n"
        "print(' '.join(sorted(m for m in sys.modules if m.startswith('pushlog.cli.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = out.stdout.strip().splitlines()[-1].split()  # after the help text
    assert loaded == ["pushlog.cli._main", "pushlog.cli._options", "pushlog.cli._shared",
                      "pushlog.cli.plan"]  # fmt: skip
    listed = subprocess.run(  # a fresh process lists every command, imported or not
        [sys.executable, "-m", "pushlog.cli", "--help"], capture_output=True, text=True, check=True
    ).stdout.split("Commands:\n", 1)[1]
    from pushlog.cli._shared import COMMANDS

    assert [line.split()[0] for line in listed.splitlines() if line.strip()] == sorted(COMMANDS)


def test_the_version_is_the_installed_one() -> None:
    """pushlog.__version__ (what every artifact records, read without importlib.metadata)
    is the version pip installed, and the one `pushlog --version` prints."""
    from importlib.metadata import version

    import pushlog

    assert pushlog.__version__ == version("pushlog")
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0 and result.output == f"pushlog, version {version('pushlog')}\n"


def test_planning_loads_neither_the_ingest_stages_nor_pandas(
    library: Library, tmp_path: Path
) -> None:
    """`pushlog plan` imports what planning needs: not scipy.stats (the tracker's, a second
    to import), pandas or pyarrow.dataset (pq.read_table's), nor scipy.linalg (numba's BLAS
    probe, 0.13 s)."""
    import subprocess
    import sys

    from pushlog.io.store.library import save_library

    maps = SAMPLES.parent / "maps"
    lib_dir = tmp_path / "lib"
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from pushlog import api\n"
        f"lib, world = api.load_planning_inputs(Path({str(lib_dir)!r}), "
        f"Path({str(maps / 'small_room.yaml')!r}))\n"
        "from pushlog.planning.planner import plan\n"
        "print(' '.join(m for m in ('scipy.stats', 'pandas', 'pyarrow.dataset', "
        "'scipy.linalg') if m in sys.modules))\n"
    )
    save_library(library, lib_dir)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == []


def test_quiet_prints_results_and_errors_only_and_verbose_adds_the_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "trials"
    main(["-q", "ingest", str(SAMPLES / "chair_pushes.mcap"), "--out", str(out), "--json"])
    got = capsys.readouterr()
    assert got.err == "" and json.loads(got.out)["kept"] > 0 and (out / "manifest.json").is_file()
    main(["-q", "ingest", str(SAMPLES / "chair_pushes.mcap"), "--out", str(tmp_path / "t2")])
    got = capsys.readouterr()  # -q: the result line on stdout, no progress on stderr
    assert got.out.startswith(f"wrote {tmp_path / 't2'}: 3 trials kept") and got.err == ""
    for flags, traceback in (["-q"], False), (["-v"], True):
        with pytest.raises(SystemExit) as exc:
            main([*flags, "ingest", str(tmp_path / "missing.mcap"), "--out", str(tmp_path / "x")])
        err = capsys.readouterr().err
        assert exc.value.code == 2 and err.rstrip().splitlines()[-1].startswith("pushlog: error: ")
        assert ("Traceback" in err) is traceback


def test_the_program_entry_keeps_exit_codes_and_flushes_its_output() -> None:
    """`python -m pushlog.cli` ends through os._exit: codes and piped output stay intact."""
    import subprocess
    import sys

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        cmd = [sys.executable, "-m", "pushlog.cli", *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)

    listed = run("data", "--json")
    assert listed.returncode == 0 and "maps" in json.loads(listed.stdout)
    bad = run("data", "nowhere.yaml")
    assert bad.returncode == 2 and bad.stderr.startswith("pushlog: error: nowhere.yaml")
    usage = run("no-such-command")
    assert usage.returncode == 2 and "No such command" in usage.stderr


def test_a_closed_full_or_ascii_stdout_gives_no_traceback(tmp_path: Path) -> None:
    """`| head -1` (the reader closes the pipe): exit 0, quietly; stdout on /dev/full: one
    line and exit 2; stdout closed: exit 0; an ASCII-only encoding: μ and σ replaced."""
    import os
    import subprocess
    import sys

    log = str(SAMPLES / "chair_pushes.bag")
    cmd = [sys.executable, "-m", "pushlog.cli", "info", log]
    proc = subprocess.Popen(
        [sys.executable, "-m", "pushlog.cli", "info", "--json", log],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(1)
    proc.stdout.close()  # the reader has what it wanted
    err = proc.stderr.read().decode()
    assert proc.wait() == 0 and "Traceback" not in err, err
    with open("/dev/full", "w") as full:  # noqa: PTH123
        run = subprocess.run(cmd, stdout=full, stderr=subprocess.PIPE, text=True, check=False)
    assert run.returncode == 2 and "Traceback" not in run.stderr, run.stderr
    assert run.stderr.strip().count("\n") == 0 and "No space left" in run.stderr
    shut = subprocess.run(
        cmd, preexec_fn=lambda: os.close(1), capture_output=False, stderr=subprocess.PIPE,
        text=True, check=False,
    )  # fmt: skip
    assert shut.returncode == 0 and "Traceback" not in shut.stderr, shut.stderr
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    lib = tmp_path / "lib"
    build = subprocess.run(
        [sys.executable, "-m", "pushlog.cli", "-q", "ingest", log, "--out", str(tmp_path / "t")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, build.stderr
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pushlog.cli",
            "-q",
            "build-library",
            str(tmp_path / "t"),
            "--out",
            str(lib),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    show = subprocess.run(
        [sys.executable, "-m", "pushlog.cli", "library", "show", str(lib)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert show.returncode == 0 and "Traceback" not in show.stderr, show.stderr
