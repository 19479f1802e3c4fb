"""Compiled programs use up the process's memory mappings (dynplate.runtime.memory_maps): freeing them
gives the mappings back, a process that frees them between pieces of work stays bounded while one that
keeps them grows by every program, and a freed program runs again (compiled again, or loaded from disk)."""

import json
import os
import subprocess
import sys

import pytest

from dynplate.runtime.memory_maps import mapping_count, mapping_limit

pytestmark = pytest.mark.skipif(mapping_count() is None or mapping_limit() is None, reason="no /proc mappings here")

PROGRAMS = """
import json, sys
import jax, jax.numpy as jnp
jax.config.update("jax_enable_x64", True)
from dynplate.runtime.memory_maps import mapping_count, mapping_limit, release_compiled_programs

def program(k):
    def f(x):
        for i in range(20):  # sorts between the steps keep them separate kernels
            x = jnp.sort(jnp.sin(x * (i + k)) + jnp.cumsum(x)[::-1])
        return x
    return jax.jit(f)

releasing = sys.argv[1] == "release"
x = jnp.linspace(0.0, 1.0, 64)
functions = [program(k) for k in range(7)]
first = functions[0](x)
start = mapping_count()
budget = 150  # mappings above the start allowed before a release
counts, released = [], 0
for f in functions[1:]:
    f(x).block_until_ready()
    counts.append(mapping_count() - start)
    if releasing:
        released += release_compiled_programs((start + budget) / mapping_limit())
again = functions[0](x)
print(json.dumps({"counts": counts, "released": released, "equal": bool((again == first).all()),
                  "left": mapping_count() - start}))
"""

STORED = """
import json, sys
import jax, jax.numpy as jnp
from dynplate.runtime.compilation_cache import enable_compilation_cache
enable_compilation_cache()
jax.config.update("jax_enable_x64", True)
from dynplate.runtime import program_cache
from dynplate.runtime.memory_maps import release_compiled_programs

@program_cache.persistent_jit
def scaled(x):
    return jnp.cumsum(x) * 3.0

x = jnp.arange(5.0)
first = scaled(x)
stored = dict(program_cache.statistics)
released = release_compiled_programs(0.0)
again = scaled(x)
print(json.dumps({"stored": stored, "after": program_cache.statistics, "released": released,
                  "equal": bool((again == first).all())}))
"""


def _run(program: str, *arguments: str, environment: dict | None = None) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", program, *arguments], capture_output=True, text=True, timeout=300, env=environment
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_freed_programs_give_their_mappings_back_and_run_again():
    kept = _run(PROGRAMS, "keep")
    freed = _run(PROGRAMS, "release")
    per_program = kept["counts"][-1] / len(kept["counts"])
    assert per_program > 30  # every program maps memory of its own (kernels, constants, data)
    assert kept["counts"] == sorted(kept["counts"]) and kept["counts"][-1] > 150 + 2 * per_program
    assert freed["released"] >= 1
    assert min(freed["counts"]) < per_program  # a release gives back all the mappings programs took
    assert max(freed["counts"]) < 150 + 2 * per_program  # bounded by the budget and one program
    assert freed["equal"] and kept["equal"]  # a freed program compiles again to the same result


def test_freed_stored_programs_are_loaded_again_from_disk(tmp_path):
    environment = {**os.environ, "DYNPLATE_CACHE_DIR": str(tmp_path)}
    environment.pop("DYNPLATE_PROGRAM_CACHE", None)
    record = _run(STORED, environment=environment)
    assert record["stored"] == {"stored": 1, "loaded": 0}
    assert record["released"] is True
    assert record["after"] == {"stored": 1, "loaded": 1}
    assert record["equal"]
