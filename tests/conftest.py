"""Test configuration: float64 everywhere, strict dtype promotion (STYLE.md) and the CPU compiler options
of dynplate.runtime.xla_flags."""

import os
import sys
from pathlib import Path

import jax
import pytest

from dynplate.runtime.memory_maps import release_compiled_programs
from dynplate.runtime.xla_flags import use_fast_cpu_compiler

# tests/ importable from every test folder (helpers such as processes.py)
sys.path.insert(0, str(Path(__file__).parent))

# Tests replace functions inside compiled programs (failure injection): an executable stored on disk
# by an earlier process would not see the replacement (dynplate.runtime.program_cache).
os.environ.setdefault("DYNPLATE_PROGRAM_CACHE", "off")

# the compiler options the command line and dynplate.enable_float64 use, before JAX first computes
use_fast_cpu_compiler()
jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")


@pytest.fixture(autouse=True)
def _free_compiled_programs():
    """After each test, free the worker's compiled programs once they hold three quarters of the memory mappings a
    process may have: a worker that compiles the whole suite's programs would otherwise exceed
    vm.max_map_count and be aborted inside LLVM (dynplate.runtime.memory_maps)."""
    yield
    release_compiled_programs()
