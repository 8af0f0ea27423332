"""pushlog: turn logged robot pushing trials into achievable push plans."""

from __future__ import annotations

from functools import cache

__all__ = ["__version__"]


@cache
def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    try:
        return version("pushlog")
    except PackageNotFoundError:  # pragma: no cover - a source tree without install
        return "0.0.0+unknown"


def __getattr__(name: str) -> str:
    """Return ``__version__`` on first use: importlib.metadata costs ~60 ms at start-up."""
    if name == "__version__":
        return _version()
    raise AttributeError(f"module 'pushlog' has no attribute {name!r}")
