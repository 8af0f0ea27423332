# The demo as a pipeline: `pushlog run pipelines/demo.yaml` (a re-run redoes only what changed).
stages:
  - name: record
    run: [record, --object, chair, --configs, "7", --trials, "8", --seed, "0", --out, "{out}"]
    out: pushlog-run/chair.mcap
  - name: ingest
    deps: [pushlog-run/chair.mcap, pipelines/sim.yaml]
    run: [ingest, pushlog-run/chair.mcap, --pipeline, pipelines/sim.yaml, --out, "{out}"]
    out: pushlog-run/trials
  - name: build-library
    deps: [pushlog-run/trials]
    run: [build-library, pushlog-run/trials, --out, "{out}"]
    out: pushlog-run/libs/chair
  - name: evaluate
    deps: [pushlog-run/libs/chair, datasets/maps/cluttered_room.yaml]
    run: [evaluate, --library, pushlog-run/libs/chair, --map, datasets/maps/cluttered_room.yaml, --goals, "5", --attempts, "3", --out, "{out}"]
    out: pushlog-run/eval
  - name: plan
    deps: [pushlog-run/libs/chair, datasets/maps/cluttered_room.yaml]
    run: [plan, --library, pushlog-run/libs/chair, --map, datasets/maps/cluttered_room.yaml, --start, "4.5", "5.2", "0", --goal, "8.5", "4.8", "0", --tries, "8", --out, "{out}"]
    out: pushlog-run/plan.mcap
  - name: execute
    deps: [pushlog-run/plan.mcap]
    run: [execute, pushlog-run/plan.mcap, --out, "{out}"]
    out: pushlog-run/run.mcap
    ok_codes: [0, 8]
