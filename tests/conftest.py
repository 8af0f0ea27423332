"""Shared fixtures: a seeded rng and sample logs written fresh into tmp directories."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from pushlog.samples import SyntheticTrack, write_session

SAMPLES = Path(__file__).resolve().parent.parent / "datasets" / "samples"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def session_log(tmp_path: Path) -> Callable[..., tuple[Path, SyntheticTrack]]:
    """Write a scripted session in a chosen format and return (path, ground truth)."""

    def make(
        name: str = "session.mcap", fmt: str | None = None, **kwargs: object
    ) -> tuple[Path, SyntheticTrack]:
        path = tmp_path / name
        track = write_session(path, fmt, **kwargs)  # type: ignore[arg-type]
        return path, track

    return make
