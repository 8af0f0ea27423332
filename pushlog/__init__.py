"""pushlog: turn logged robot pushing trials into achievable push plans."""

from __future__ import annotations

__all__ = ["__version__", "package_versions"]

# The one place the version is written: pyproject.toml reads it from here (setuptools'
# ``attr:``, parsed without importing). Not looked up with importlib.metadata, which costs
# about 60 ms of every command's start-up; a test checks it against the installed metadata.
__version__ = "0.1.0"

# the packages whose versions move numeric results (recording, planning, the simulator)
_RESULT_PACKAGES = ("numpy", "scipy", "numba", "pybullet", "shapely", "ompl", "pyarrow")


def package_versions() -> dict[str, str]:
    """Return the Python version and those of the packages results depend on.

    The same code and seed give the same results on one install; another install (other
    package versions) may record slightly different trials and so other rows.
    """
    import platform  # noqa: PLC0415
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    out = {"python": platform.python_version(), "pushlog": __version__}
    for name in _RESULT_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out
