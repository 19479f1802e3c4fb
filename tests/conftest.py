"""Test configuration: float64 everywhere and strict dtype promotion (STYLE.md)."""

import os
import sys
from pathlib import Path

import jax

# tests/ importable from every test folder (helpers such as processes.py)
sys.path.insert(0, str(Path(__file__).parent))

# Tests replace functions inside compiled programs (failure injection): an executable stored on disk
# by an earlier process would not see the replacement (dynplate.runtime.program_cache).
os.environ.setdefault("DYNPLATE_PROGRAM_CACHE", "off")
# Each test worker keeps its own compilation cache (the commands it starts share it): a worker
# deserialises only what it and its commands compiled, not the other worker's programs as well. A clean
# run has lost a worker to a crash inside JAX's deserialisation of a cached executable
# (get_executable_and_time; the entries are checksummed, so not a torn file): fewer reads, fewer chances.
_worker = os.environ.get("PYTEST_XDIST_WORKER")
if _worker and "DYNPLATE_CACHE_DIR" not in os.environ:
    _base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "dynplate"
    os.environ["DYNPLATE_CACHE_DIR"] = str(_base / f"pytest-{_worker}")

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
