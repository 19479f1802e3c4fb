"""What every command of the Python API does before it computes."""

from dynplate.core.platelet import require_float64
from dynplate.runtime.memory_maps import release_compiled_programs


def before_computing() -> None:
    """Raise unless JAX runs in float64, and free the compiled programs of earlier commands where they
    hold three quarters of the memory mappings a process may have (a notebook that went through many panel layouts;
    :mod:`dynplate.runtime.memory_maps`)."""
    require_float64()
    release_compiled_programs()
