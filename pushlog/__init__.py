"""pushlog: turn logged robot pushing trials into achievable push plans."""

from __future__ import annotations

from functools import cache

__all__ = ["__version__", "package_versions"]

# the packages whose versions move numeric results (recording, planning, the simulator)
_RESULT_PACKAGES = ("numpy", "scipy", "numba", "pybullet", "shapely", "ompl", "pyarrow")


@cache
def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    try:
        return version("pushlog")
    except PackageNotFoundError:  # pragma: no cover - a source tree without install
        return "0.0.0+unknown"


def package_versions() -> dict[str, str]:
    """Return the Python version and those of the packages results depend on.

    The same code and seed give the same results on one install; another install (other
    package versions) may record slightly different trials and so other rows.
    """
    import platform  # noqa: PLC0415
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    out = {"python": platform.python_version(), "pushlog": _version()}
    for name in _RESULT_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def __getattr__(name: str) -> str:
    """Return ``__version__`` on first use: importlib.metadata costs ~60 ms at start-up."""
    if name == "__version__":
        return _version()
    raise AttributeError(f"module 'pushlog' has no attribute {name!r}")
