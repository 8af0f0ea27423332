"""I/O benchmark: pose extraction speed against a bare mcap loop, and peak memory on ~1 GB.

    .venv/bin/python benchmarks/bench_io.py [--messages 200000] [--big-gb 1.0] [--keep DIR]

1. Writes a 200 000-message MCAP in the recorder's canonical layout (/tf with robot and
   object, /cmd_vel, /robot/pose, /chair/pose; 4 messages per 30 Hz tick), then times
   (a) a bare ``mcap`` ``iter_messages`` loop over every message of the file and
   (b) ``pushlog.io.extract`` of robot pose, object pose and command from the same file,
   and prints both rates and their ratio (target: extraction ≥ 0.7× the bare loop).
2. Writes a ~1 GB MCAP of the same layout plus a 100 kB /camera/image_raw/compressed
   stream at 30 Hz (what makes real logs big), and measures the peak RSS of a fresh process
   that extracts the roles from it (target: < 300 MB).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from pushlog.io import messages as m
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.io.typestores import ros2_typestore

STEP = 33_333_333
T0 = 1_700_000_000_000_000_000


def write_log(path: Path, ticks: int, image_bytes: int = 0) -> int:
    """Write ``ticks`` 30 Hz ticks of the canonical topics (+ images); return messages."""
    store = ros2_typestore()
    rng = np.random.default_rng(0)
    with path.open("wb") as f:
        w = McapWriter(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="pushlog bench")
        chans = {}
        for topic, msgtype in [
            ("/tf", "tf2_msgs/msg/TFMessage"),
            ("/cmd_vel", "geometry_msgs/msg/Twist"),
            ("/robot/pose", "geometry_msgs/msg/PoseStamped"),
            ("/chair/pose", "geometry_msgs/msg/PoseStamped"),
            ("/camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage"),
        ]:
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            sid = w.register_schema(msgtype, "ros2msg", text.encode())
            chans[topic] = (w.register_channel(topic, "cdr", sid), msgtype)
        n = 0

        def put(topic: str, t: int, msg: object) -> None:
            nonlocal n
            cid, msgtype = chans[topic]
            w.add_message(
                cid, log_time=t, data=bytes(store.serialize_cdr(msg, msgtype)), publish_time=t
            )
            n += 1

        for k in range(ticks):
            t = T0 + k * STEP
            s = k / 30.0
            robot = (0.1 * s, 0.05 * np.sin(s), 0.01 * s)
            chair = (1.0 + 0.1 * s, 0.0, 0.02 * s)
            put(
                "/tf",
                t,
                m.tf_message(store, t, [("map", "base_link", robot), ("map", "chair", chair)]),
            )
            put("/cmd_vel", t, m.twist(store, (0.3, 0.0, 0.01)))
            put("/robot/pose", t, m.pose_stamped(store, t, "map", robot))
            put("/chair/pose", t, m.pose_stamped(store, t, "map", chair))
            if image_bytes:
                img = m.default_message(
                    store,
                    "sensor_msgs/msg/CompressedImage",
                    header=m.header(store, t, "camera"),
                    format="jpeg",
                    data=rng.integers(0, 256, image_bytes, dtype=np.uint8),
                )
                put("/camera/image_raw/compressed", t, img)
        w.finish()
    return n


def bare_loop(path: Path, topics: list[str] | None = None) -> tuple[int, float]:
    t0 = time.perf_counter()
    n = 0
    with path.open("rb") as f:
        for _ in make_reader(f).iter_messages(topics=topics, log_time_order=True):
            n += 1
    return n, time.perf_counter() - t0


def pushlog_extract(path: Path) -> tuple[int, float]:
    t0 = time.perf_counter()
    with open_log(path) as reader:
        ex = extract(reader, TopicMap(events=None))
    return len(ex.robot) + len(ex.object) + len(ex.command), time.perf_counter() - t0


def child_peak_rss(path: Path) -> tuple[float, float]:
    """Run an extraction in a fresh process; return its peak RSS (MB) and wall time (s)."""
    here = str(Path(__file__).parent)
    code = (
        f"import resource, sys, time; from pathlib import Path;"
        f"sys.path.insert(0, {here!r}); from bench_io import pushlog_extract;"
        f"n, dt = pushlog_extract(Path({str(path)!r}));"
        f"print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, dt)"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    rss, dt = out.stdout.split()
    return float(rss), float(dt)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--messages", type=int, default=200_000)
    ap.add_argument("--big-gb", type=float, default=1.0)
    ap.add_argument("--keep", type=Path, default=None, help="directory to keep the logs in")
    args = ap.parse_args()
    tmp = args.keep or Path(tempfile.mkdtemp(prefix="pushlog-bench-"))
    tmp.mkdir(parents=True, exist_ok=True)

    small = tmp / "poses_200k.mcap"
    if not small.exists():
        write_log(small, args.messages // 4)
    n_bare, t_bare = bare_loop(small)
    n_topics, t_topics = bare_loop(small, ["/tf", "/cmd_vel"])
    best = min(pushlog_extract(small)[1] for _ in range(3))
    t_bare = min(t_bare, *(bare_loop(small)[1] for _ in range(2)))
    rate_bare = n_bare / t_bare
    rate_ex = n_bare / best
    print(f"file: {small} ({small.stat().st_size / 1e6:.1f} MB, {n_bare} messages)")
    print(f"bare mcap iter_messages, all topics:     {t_bare:.3f} s  {rate_bare:,.0f} msg/s")
    rate_topics = n_topics / t_topics
    print(f"bare mcap iter_messages, /tf + /cmd_vel: {t_topics:.3f} s  {rate_topics:,.0f} msg/s")
    print(f"pushlog extract (robot, object, command): {best:.3f} s  {rate_ex:,.0f} msg/s")
    print(f"ratio extract / bare loop: {rate_ex / rate_bare:.2f}x  (target >= 0.7x)")

    big = tmp / "big.mcap"
    if args.big_gb > 0:
        if not big.exists():
            image = 100_000
            ticks = int(args.big_gb * 1e9 / (image + 600))
            t0 = time.perf_counter()
            write_log(big, ticks, image_bytes=image)
            print(f"wrote {big} in {time.perf_counter() - t0:.1f} s")
        rss, dt = child_peak_rss(big)
        print(
            f"peak RSS extracting from {big.stat().st_size / 1e9:.2f} GB: {rss:.0f} MB "
            f"in {dt:.1f} s  (target < 300 MB)"
        )
    if args.keep is None:
        for p in (small, big):
            p.unlink(missing_ok=True)
        tmp.rmdir()


if __name__ == "__main__":
    main()
