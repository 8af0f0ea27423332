# The demo as a pipeline: what `pushlog demo` runs (`pushlog demo --quick` with the quick
# profile). `pushlog run pipelines/demo.yaml` runs it into pushlog-run/; a re-run redoes
# only what changed. Variables: `--set dir=DIR`, `--profile quick`.
vars:
  dir: pushlog-run
  configs: 7
  trials: 8
  scene: datasets/maps/cluttered_room.yaml
  start: [4.5, 5.2, 0]
  goal: [8.5, 4.8, 0]
  max_pushes: 60
  predict: 20   # model executions of the plan: its chance to place and the pushes it takes
profiles:
  quick:   # the reduced run the tests use: 7 configurations × 3 trials, the small room
    trials: 3
    scene: datasets/maps/small_room.yaml
    start: [1.5, 1.5, 0]
    goal: [4.2, 2.0, 1.0]
    max_pushes: 10
    predict: 2
stages:
  - name: record
    run: [record, --object, chair, --configs, "{configs}", --trials, "{trials}", --seed, "0", --out, "{out}"]
    out: "{dir}/chair.mcap"
  - name: ingest
    deps: ["{dir}/chair.mcap", pipelines/sim.yaml]
    run: [ingest, "{dir}/chair.mcap", --pipeline, pipelines/sim.yaml, --out, "{out}"]
    out: "{dir}/trials"
  - name: build-library
    deps: ["{dir}/trials"]
    run: [build-library, "{dir}/trials", --out, "{out}"]
    out: "{dir}/libs/chair"
  - name: show
    run: [library, show, "{dir}/libs/chair"]
  - name: plot
    deps: ["{dir}/libs/chair"]
    run: [library, plot, "{dir}/libs/chair", --out, "{out}"]
    out: "{dir}/library.png"
  - name: plan
    deps: ["{dir}/libs/chair", "{scene}"]
    run: [plan, --library, "{dir}/libs/chair", --map, "{scene}", --start, "{start}", --goal, "{goal}", --tries, "8", --improve, "3000", --risk-weight, "1", --predict, "{predict}", --out, "{out}"]
    out: "{dir}/plan.mcap"
  - name: execute
    deps: ["{dir}/plan.mcap"]
    run: [execute, "{dir}/plan.mcap", --out, "{out}", --max-pushes, "{max_pushes}"]
    out: "{dir}/run.mcap"
    ok_codes: [0, 8]   # 8: not placed (a limit reached); the demo's artifacts are still there
