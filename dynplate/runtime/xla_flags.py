"""XLA's CPU compiler options dynplate runs with, added to ``XLA_FLAGS`` before JAX first computes.

``--xla_cpu_use_fusion_emitters=false``: XLA:CPU's newer fusion emitters (the default in the jaxlib
dynplate pins) compile each fused kernel through an MLIR pipeline of its own; the classic emitters
compile the same fusions in 35-55% less time and run them as fast or faster (measured on this
project's programs: the rigid odd-system assembly 3.0-3.5 -> 1.6-2.1 s to compile, 0.08 -> 0.06 s to
run; a flexible coupled map's first solve 5.0 -> 3.1 s, its JVP 6.9 -> 4.9 s, the same run times;
whole commands side by side: examples/benchmark_compiler.py). The results are the same: a rigid
command's to the last digit, a flexible equilibrium's to 6e-14 (other code for the same operations).

XLA reads ``XLA_FLAGS`` once, when JAX's backend is created (its first computation, not ``import
jax``): :func:`use_fast_cpu_compiler` is called by :func:`dynplate.enable_float64` (the call every
script and the command line make first) and by the test suite's configuration; after JAX has computed
anything it changes nothing. A flag the user's own ``XLA_FLAGS`` already sets, to either value, is
left as the user set it.
"""

import os

VARIABLE = "XLA_FLAGS"
FAST_COMPILE_FLAGS = ("--xla_cpu_use_fusion_emitters=false",)


def use_fast_cpu_compiler() -> None:
    """Add each of :data:`FAST_COMPILE_FLAGS` to ``XLA_FLAGS`` unless it names that flag already."""
    flags = os.environ.get(VARIABLE, "").split()
    named = {flag.split("=", 1)[0] for flag in flags}
    added = [flag for flag in FAST_COMPILE_FLAGS if flag.split("=", 1)[0] not in named]
    if added:
        os.environ[VARIABLE] = " ".join(flags + added)
