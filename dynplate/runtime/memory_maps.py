"""The process's memory mappings, which compiled programs use up: a long process frees its compiled
programs before it runs out of them.

On CPU every kernel of an XLA executable is linked into memory of its own (code, constants and data
mapped separately): about 380 mappings for a program of 240 kernels, measured, and a boundary-integral
assembly has hundreds of kernels. Linux caps a process at ``vm.max_map_count`` mappings (65530 by
default); a process that keeps compiling or loading programs of many shapes (a test worker, a sweep
worker going through many panel layouts, a notebook) reaches it and LLVM aborts the process ("Unable to
allocate section memory", or a segmentation fault while an executable is loaded from JAX's cache).
Freeing JAX's caches of compiled programs, and the programs :mod:`dynplate.runtime.program_cache` holds,
unmaps them (measured: back to within a few mappings of the start); the next call compiles again, or
loads from the persistent compilation cache.

Elsewhere than Linux neither number is known and nothing is freed.
"""

import gc
from pathlib import Path

# Free the compiled programs once three quarters of the allowed mappings are in use: the quarter left
# (16 000 by default) holds some 40 more large programs, far more than one test or sweep block adds
# (3 700 at most in the test suite, measured); freeing sooner would compile and load them again more often.
RELEASE_FRACTION = 0.75
_MAPS = Path("/proc/self/maps")
_LIMIT = Path("/proc/sys/vm/max_map_count")


def mapping_count() -> int | None:
    """Memory mappings of this process now (None where the system does not say)."""
    try:
        return _MAPS.read_bytes().count(b"\n")  # 30 ms at 54 000 mappings, 0.2 ms at 130
    except OSError:
        return None


def mapping_limit() -> int | None:
    """The most mappings a process may have (``vm.max_map_count``; None where the system does not say)."""
    try:
        return int(_LIMIT.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def release_compiled_programs(fraction: float = RELEASE_FRACTION) -> bool:
    """Free every compiled program of this process if its mappings exceed ``fraction`` of the limit;
    True where it did. Call between pieces of work (tests, sweep blocks), never inside one."""
    count, limit = mapping_count(), mapping_limit()
    if count is None or limit is None or count <= fraction * limit:
        return False
    import jax

    from dynplate.runtime.program_cache import forget_programs

    forget_programs()
    jax.clear_caches()
    gc.collect()
    return True
