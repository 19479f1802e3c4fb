"""The versions of dynplate and of the libraries that shape its results, recorded in every output file
and part of the key of every stored program (:mod:`dynplate.runtime.program_cache`)."""

import importlib.metadata
import os
from functools import cache

# Distributions whose versions change what dynplate computes or compiles.
RECORDED = ("dynplate", "jax", "jaxlib", "diffrax", "equinox", "lineax", "optimistix", "numpy", "scipy", "h5py")
# Environment switches that change the compiled programs (equinox's runtime checks: a host callback
# or NaN).
SWITCHES = ("EQX_ON_ERROR",)


@cache
def versions() -> dict[str, str]:
    """``{"<name>_version": version}`` of each distribution in RECORDED that is installed."""
    found = {}
    for name in RECORDED:
        try:
            found[f"{name}_version"] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    return found


def switches() -> dict[str, str]:
    """The environment switches in SWITCHES as set now ('' where unset)."""
    return {name: os.environ.get(name, "") for name in SWITCHES}


def dynplate_version() -> str:
    """dynplate's own version (``dynplate.__version__``)."""
    return importlib.metadata.version("dynplate")
