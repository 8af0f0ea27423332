"""Map files: pushlog scene YAML and ROS ``map_server`` YAML with its image.

:func:`load_world` tells them apart by their keys. A scene file is built by
:func:`pushlog.planning.world.scene_world` (its format is described there). A ROS map YAML
has ``image``, ``resolution``, ``origin`` [x, y, yaw], ``negate``, ``occupied_thresh``,
``free_thresh`` and ``mode`` (trinary, scale or raw), read as map_server reads them;
occupied and unknown cells are obstacles.
"""

from __future__ import annotations

import functools
import math
import warnings
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from pushlog.errors import ConfigError
from pushlog.limits import MAP_CELLS, load_yaml
from pushlog.planning.world import DEFAULT_RESOLUTION, Grid, World, _short, scene_world
from pushlog.shipped import resolve


class MapMode(StrEnum):
    """How map_server reads a map image's grey levels (its YAML's ``mode``)."""

    TRINARY = "trinary"  # each cell free, occupied or unknown by the two thresholds
    SCALE = "scale"  # levels between the thresholds scaled to occupancies between 0 and 100
    RAW = "raw"  # each pixel value is the occupancy as it is


_MAP_MODES = tuple(m.value for m in MapMode)
_MAP_FIX = "see the map_server format: image, resolution, origin [x, y, yaw], negate, thresholds"


def _map_server_fields(
    doc: dict[str, Any], path: Path
) -> tuple[Path, float, list[float], int, float, MapMode]:
    """Return a map_server YAML's image, resolution, origin, negate, free_thresh and mode.

    Raises:
        ConfigError: naming the key whose value is missing, of the wrong type or out of range.
    """
    number = functools.partial(_number, path)
    for key in ("image", "resolution", "origin"):
        if key not in doc:
            raise ConfigError(path, f"not a map_server map (no {key!r})", _MAP_FIX)
    if not isinstance(doc["image"], str) or not isinstance(doc["origin"], list):
        raise ConfigError(
            path,
            "not a map_server map: image must be a file name and origin a list [x, y, yaw]",
            _MAP_FIX,
        )
    image = path.parent / doc["image"]
    res = number(doc["resolution"], "resolution")
    origin = [number(v, "origin") for v in doc["origin"]]
    negate = doc.get("negate", 0)
    occ_t = number(doc.get("occupied_thresh", 0.65), "occupied_thresh")
    free_t = number(doc.get("free_thresh", 0.196), "free_thresh")
    mode = doc.get("mode", MapMode.TRINARY.value)
    if mode not in _MAP_MODES:
        raise ConfigError(
            path, f"mode {_short(mode)} is not one of {', '.join(_MAP_MODES)}", _MAP_FIX
        )
    if negate not in (0, 1) or isinstance(negate, float):  # True and False are 1 and 0
        raise ConfigError(path, f"negate {_short(negate)} is not 0 or 1", _MAP_FIX)
    if not (0 <= free_t < occ_t <= 1):  # also refuses NaN
        raise ConfigError(
            path,
            f"free_thresh {free_t} and occupied_thresh {occ_t} are not 0 <= free < occupied <= 1",
            "use e.g. free_thresh: 0.196, occupied_thresh: 0.65",
        )
    _check_grid(path, res, origin)
    return image, res, origin, int(negate), free_t, MapMode(mode)


def _number(path: Path, value: object, key: str) -> float:
    """Return a map_server number (``key``'s ``value``), or refuse it naming the key.

    YAML's true/false are not numbers, though float() takes them; a number written as text
    ("1.0e9", which PyYAML leaves a string) is one, as map_server reads it.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(path, f"{key}: {_short(value)} is not a number", _MAP_FIX)
    try:
        return float(value)
    except OverflowError as err:
        raise ConfigError(path, f"{key}: the number is too large", _MAP_FIX) from err
    except ValueError as err:
        raise ConfigError(path, f"{key}: {_short(value)} is not a number", _MAP_FIX) from err


def _check_grid(path: Path, res: float, origin: list[float]) -> None:
    """Refuse an origin that is not 3 finite numbers with yaw 0, or a cell size out of (0, 10]."""
    if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
        raise ConfigError(
            path, f"origin {_short(origin)} is not 3 finite numbers", "write origin: [x, y, yaw]"
        )
    if not (math.isfinite(res) and 0 < res <= 10.0):
        raise ConfigError(
            path, f"resolution {res} m is not in (0, 10]", "give the cell size in metres, e.g. 0.05"
        )
    if abs(origin[2]) > 1e-9:
        raise ConfigError(
            path,
            f"rotated map origins (yaw {origin[2]}) are not supported",
            "re-save the map with yaw 0",
        )


def ros_map_world(doc: dict[str, Any], path: Path) -> World:
    """Build a world from a ROS ``map_server`` YAML and its image."""
    from PIL import Image  # noqa: PLC0415 - only for ROS maps

    image, res, origin, negate, free_t, mode = _map_server_fields(doc, path)
    Image.MAX_IMAGE_PIXELS = MAP_CELLS.value  # Pillow's own bomb check, at pushlog's limit
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # checked below
            with Image.open(image) as im:  # reads the header only: the size is checked first
                MAP_CELLS.check(path, float(im.size[0]) * float(im.size[1]), "the map image")
                pixels = np.asarray(im.convert("L"), dtype=np.float64)
    except Image.DecompressionBombError as err:
        MAP_CELLS.check(path, math.inf, f"the map image {str(image)!r}")
        raise AssertionError from err  # not reached: the check above raises
    except (OSError, ValueError) as err:
        raise ConfigError(
            path, f"cannot read the map image {str(image)!r} ({err})", "check the 'image' entry"
        ) from err
    if mode is MapMode.RAW:
        occ = pixels >= 50  # raw values are occupancy percentages
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        occ = p > free_t  # occupied (> occupied_thresh) and unknown cells are both obstacles
    occ = occ[::-1, :]  # image rows run from the top; the grid's from the origin up
    h, w = occ.shape
    grid = Grid.from_occupied((origin[0], origin[1]), res, occ)
    return World(w * res, h * res, grid, (), str(path))


def load_world(path: Path | str, resolution: float = DEFAULT_RESOLUTION) -> World:
    """Load a scene YAML or a ROS map YAML (told apart by their keys).

    Raises:
        ConfigError: on a missing, malformed or unsupported file.
    """
    p = resolve(path)
    doc = load_yaml(p, "the map", "fix the syntax")
    if isinstance(doc, dict) and "image" in doc:
        return ros_map_world(doc, p)
    return scene_world(doc, p, resolution)
