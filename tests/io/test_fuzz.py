"""Random truncations and byte flips end in a clean PushlogError or a correct salvage."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from pushlog.apps.samples import write_session
from pushlog.errors import PushlogError
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap

N_CASES = int(os.environ.get("PUSHLOG_FUZZ_CASES", "80"))


def _read_everything(path: Path, *, salvage: bool) -> list[tuple[str, int]]:
    out = []
    with open_log(path, salvage=salvage) as reader:
        for topic, samples in reader.samples(sorted(reader.topics)):
            out.extend((topic, int(getattr(s, "t_ns", 0))) for s in samples)
        if not salvage:
            extract(reader, TopicMap())
    return out


@pytest.mark.parametrize("name", ["f.mcap", "f.bag"])
def test_fuzzed_logs_fail_cleanly(tmp_path: Path, name: str) -> None:
    rng = np.random.default_rng(7)
    src = tmp_path / name
    write_session(src)
    original = src.read_bytes()
    truth = Counter(_read_everything(src, salvage=False))
    target = tmp_path / f"x_{name}"
    outcomes = {"error": 0, "ok": 0, "salvaged": 0}
    for i in range(N_CASES):
        data = bytearray(original)
        if i % 2 == 0:
            data = data[: int(rng.integers(0, len(data)))]
        else:
            for pos in rng.integers(0, len(data), size=int(rng.integers(1, 8))):
                data[int(pos)] ^= int(rng.integers(1, 256))
        target.write_bytes(bytes(data))
        try:
            _read_everything(target, salvage=False)
            outcomes["ok"] += 1
        except PushlogError:
            outcomes["error"] += 1
        if name.endswith(".mcap"):
            try:
                got = _read_everything(target, salvage=True)
            except PushlogError:
                continue
            outcomes["salvaged"] += 1
            if i % 2 == 0:
                # a truncation's salvage recovers a subset of the original samples, exactly
                assert not Counter(got) - truth
            else:
                # a flip may change values inside a payload, never add messages
                with open_log(target, salvage=True) as reader:
                    assert reader.salvage is not None
                    assert reader.salvage.recovered_messages <= 2177
    assert outcomes["error"] > 0
    if name.endswith(".mcap"):
        assert outcomes["salvaged"] > 0
