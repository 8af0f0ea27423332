"""Import pybullet without its banner ("pybullet build time: …" on stderr at import)."""

from __future__ import annotations

import os
import sys
from typing import Any


def _quiet_import() -> Any:  # noqa: ANN401 - the pybullet module
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet  # noqa: PLC0415

        return pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


pb = _quiet_import()
