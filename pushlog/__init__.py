"""pushlog: turn logged robot pushing trials into achievable push plans."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("pushlog")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
