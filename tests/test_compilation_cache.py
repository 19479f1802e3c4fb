"""The persistent compilation cache (dynplate.runtime.compilation_cache): a second process compiles nothing
new, the folder is named by the JAX and dynplate versions, and a changed program gets a new entry;
the programs of dynplate.runtime.program_cache: a second process loads them instead of tracing, also after
they were stored again over a full compilation cache, and their keys change with dynplate's source,
JAX and the arguments."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest

import dynplate
from dynplate.runtime.compilation_cache import cache_directory

OMEGA = [sys.executable, "-m", "dynplate.cli", "omega", "--shape", "circle", "--resolution", "2", "--json"]
PROGRAM = """
import sys
import jax
import pytest
from dynplate.runtime.compilation_cache import enable_compilation_cache
enable_compilation_cache()
jax.config.update("jax_enable_x64", True)
print(jax.jit(lambda x: x * float(sys.argv[1]))(2.0))
"""


LOADED = """
import json, sys
from dynplate.cli import main
from dynplate.runtime import program_cache
main(["omega", "--shape", "circle", "--resolution", "2", "--json"])
main(["equilibrium", sys.argv[1], "--json"])
print(json.dumps(program_cache.statistics), file=sys.stderr)
"""
FLEXIBLE = (
    '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 8.0\nrigidity = 3.0\n'
    "[run]\nt_end = 1.0\n[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
)


def run(command: list[str], cache: Path) -> str:
    environment = {**os.environ, "DYNPLATE_CACHE_DIR": str(cache)}
    environment.pop("DYNPLATE_PROGRAM_CACHE", None)  # the user's setting: programs on disk
    done = subprocess.run(command, capture_output=True, text=True, env=environment, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def entries(cache: Path) -> set[str]:
    return {str(path.relative_to(cache)) for path in cache.rglob("*") if path.is_file()}


@pytest.mark.slow  # 12 s; the loading process is checked by the fast tests
def test_second_process_adds_no_entries_and_gives_the_same_result(tmp_path):
    first = json.loads(run(OMEGA, tmp_path))
    filled = entries(tmp_path)
    assert filled, "the first process wrote no cache entries"
    second = json.loads(run(OMEGA, tmp_path))
    assert entries(tmp_path) == filled
    assert second["omega"] == first["omega"]


def test_folder_is_named_by_the_versions_and_can_be_switched_off(tmp_path, monkeypatch):
    monkeypatch.setenv("DYNPLATE_CACHE_DIR", str(tmp_path))
    assert cache_directory() == tmp_path / f"jax-{jax.__version__}-dynplate-{dynplate.__version__}"
    monkeypatch.setenv("DYNPLATE_CACHE_DIR", "off")
    assert cache_directory() is None


def test_a_changed_program_is_compiled_anew(tmp_path):
    run([sys.executable, "-c", PROGRAM, "2"], tmp_path)
    before = entries(tmp_path)
    run([sys.executable, "-c", PROGRAM, "2"], tmp_path)
    assert entries(tmp_path) == before
    run([sys.executable, "-c", PROGRAM, "3"], tmp_path)
    assert len(entries(tmp_path) - before) >= 1


def _loading_processes(tmp_path):
    """(cache folder, process): each call of ``process`` runs the rigid and the flexible command in a new
    process on that cache and returns (omega, phi_c, n0(-1), the stored programs' counts)."""
    scene = tmp_path / "flexible.toml"
    scene.write_text(FLEXIBLE)
    cache = tmp_path / "cache"
    environment = {**os.environ, "DYNPLATE_CACHE_DIR": str(cache)}
    environment.pop("DYNPLATE_PROGRAM_CACHE", None)

    def process():
        done = subprocess.run(
            [sys.executable, "-c", LOADED, str(scene)], capture_output=True, text=True, env=environment, timeout=300
        )
        assert done.returncode == 0, done.stderr
        records = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
        return (
            records[0]["omega"],
            records[1]["phi_c"],
            records[1]["deflection"],
            json.loads(done.stderr.splitlines()[-1]),
        )

    return cache, process


def test_second_process_loads_the_programs_instead_of_tracing(tmp_path):
    """A rigid and a flexible command: the second process traces no stored program, loads every one
    the first stored, and prints the same results (bit for bit)."""
    cache, process = _loading_processes(tmp_path)
    *first, counts = process()
    programs = {path.name for path in cache.rglob("programs/*")}
    assert counts["stored"] >= 5 and counts["loaded"] == 0 and len(programs) == counts["stored"]
    *second, reloaded = process()
    assert reloaded == {"stored": 0, "loaded": counts["stored"]}
    assert {path.name for path in cache.rglob("programs/*")} == programs
    assert second == first


@pytest.mark.slow  # 45 s: three processes
def test_programs_stored_over_a_full_compilation_cache_load(tmp_path):
    """Stored again while JAX's compilation cache holds every compiled program (as after an edit of the
    source that leaves the programs unchanged), then loaded: a serialised executable failed here (why
    the module stores StableHLO)."""
    cache, process = _loading_processes(tmp_path)
    *first, _ = process()
    programs = {path.name for path in cache.rglob("programs/*")}
    for path in cache.rglob("programs/*"):
        path.unlink()
    *stored, counts = process()
    *third, reloaded = process()
    assert counts["stored"] == len(programs) and reloaded == {"stored": 0, "loaded": len(programs)}
    assert stored == third == first


def test_the_source_hash_covers_every_module_of_both_packages():
    """The key's source part reads every .py file of dynplate and integrators (it once read none: the
    path climbed from a moved module to a folder that does not exist, so an edit kept old programs)."""
    import integrators
    from dynplate.runtime import program_cache

    expected = {
        path.resolve() for package in (dynplate, integrators) for path in Path(package.__file__).parent.rglob("*.py")
    }
    found = set(program_cache.source_files())
    assert found == expected and len(found) > 100
    assert Path(program_cache.__file__).resolve() in found
    assert program_cache.source_hash() != hashlib.sha256().hexdigest()  # not the hash of nothing


def test_program_keys_change_with_the_source_the_libraries_and_the_arguments(monkeypatch):
    """The key holds the source, every recorded library version (JAX, diffrax, equinox, lineax,
    optimistix, ...; before: JAX and jaxlib only), the EQX_ON_ERROR switch and the arguments."""
    from dynplate.geometry.body import _surface_of_profile
    from dynplate.runtime import program_cache, versions

    signature = ("tree", (), (((4,), "<f8"),))
    key = _surface_of_profile.key(signature)
    assert _surface_of_profile.key(signature) == key
    assert _surface_of_profile.key(("tree", (), (((5,), "<f8"),))) != key
    monkeypatch.setattr(program_cache, "source_hash", lambda: "edited")
    assert _surface_of_profile.key(signature) != key
    monkeypatch.undo()
    for name in ("jax", "diffrax", "equinox", "lineax", "optimistix"):
        installed = versions.versions()
        monkeypatch.setattr(versions, "versions", lambda: {**installed, f"{name}_version": "0.0.0"})
        assert _surface_of_profile.key(signature) != key, name
        monkeypatch.undo()
    assert _surface_of_profile.key(signature) == key
    monkeypatch.setenv("EQX_ON_ERROR", "breakpoint" if os.environ.get("EQX_ON_ERROR") != "breakpoint" else "nan")
    assert _surface_of_profile.key(signature) != key


def test_programs_load_once_across_threads_and_warm_without_running(tmp_path, monkeypatch):
    """Threads asking for a program at once share one export (same signature) or export side by side
    (other shapes); ``warm`` stores and compiles without running, and the next call adds nothing."""
    import threading

    import jax.numpy as jnp
    import numpy as np

    from dynplate.runtime import program_cache

    monkeypatch.setattr(program_cache, "_directory", tmp_path)
    monkeypatch.setattr(program_cache, "statistics", {"stored": 0, "loaded": 0})
    runs = []
    program = program_cache.persistent_jit(lambda x: (runs.append(1), 2.0 * x + 1.0)[1])
    same = [jnp.arange(4.0)] * 2
    threads = [
        threading.Thread(target=lambda x: np.testing.assert_array_equal(program(x), 2 * x + 1), args=(x,))
        for x in same + [jnp.arange(5.0), jnp.arange(6.0)]
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert program_cache.statistics == {"stored": 3, "loaded": 0} and len(runs) == 3  # one trace each
    program.warm(jnp.zeros(7))
    assert program_cache.statistics["stored"] == 4 and len(runs) == 4
    np.testing.assert_array_equal(program(jnp.arange(7.0)), 2 * jnp.arange(7.0) + 1)
    assert program_cache.statistics == {"stored": 4, "loaded": 0} and len(runs) == 4


SEGMENT = """
import math, sys
import dynplate.cli
dynplate.cli.enable_float64()  # as every computing command starts
import jax.numpy as jnp
from dynplate.core.scene import load_scene
from integrators.preparation import prepare
from integrators.segment import run_segment
from integrators.system import scalar as s
system, y0, _ = prepare(load_scene(sys.argv[1]))
lowered = run_segment.lower(system, s(1.0), y0, s(0.1), s(-math.pi), s(math.pi), jnp.asarray(10),
                                jnp.asarray(0), rtol=s(1e-5), atol=s(1e-7), dtmin=s(1e-8))
print("callback" in lowered.as_text())
"""


# 35 s: a stored segment is loaded again in the fast test_trajectory_segment_is_stored_and_loaded_by_the_next_process
@pytest.mark.slow
def test_the_direct_trajectory_segment_can_be_stored(tmp_path):
    """JAX does not store a program with a host callback in its persistent cache; diffrax's dt0 check
    put one in every trajectory segment (equinox's error_if), so the direct mode's segment was compiled
    again in every process. With the command line's cache set-up (EQX_ON_ERROR=nan) it has none."""
    scene = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "flexible_tumbling.toml"
    environment = {
        **os.environ,
        "PYTHONPATH": str(Path(__file__).resolve().parents[1]),
        "DYNPLATE_CACHE_DIR": str(tmp_path),
    }
    environment.pop("EQX_ON_ERROR", None)
    done = subprocess.run(
        [sys.executable, "-c", SEGMENT, str(scene)], capture_output=True, text=True, env=environment, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "False"


SEGMENT_STORED = """
import json, sys
from dynplate.cli import main
from dynplate.runtime import program_cache
main(["simulate", sys.argv[1], "-o", sys.argv[2], "--set", "run.max_revolutions=1", "--json"])
from integrators.segment import run_segment  # after the command set equinox up (EQX_ON_ERROR)
print(json.dumps({**program_cache.statistics,
                  "segment": [future.result() is not None
                              for future in run_segment._programs.values()]}),
      file=sys.stderr)
"""


def test_trajectory_segment_is_stored_and_loaded_by_the_next_process(tmp_path):
    """The trajectory segment (diffeqsolve with its events) is a stored program: export refused it
    before (the event root find's QR is a LAPACK call without a cross-version guarantee), so every
    process traced it again (1.5-2 s for a tabulated run, more for the direct mode's)."""
    scene = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "jeffery_ellipse.toml"
    environment = {**os.environ, "DYNPLATE_CACHE_DIR": str(tmp_path / "cache")}
    environment.pop("DYNPLATE_PROGRAM_CACHE", None)

    def process(output: str) -> dict:
        done = subprocess.run(
            [sys.executable, "-c", SEGMENT_STORED, str(scene), str(tmp_path / output)],
            capture_output=True,
            text=True,
            env=environment,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        last = [json.loads(stream.strip().splitlines()[-1]) for stream in (done.stderr, done.stdout)]
        return tuple(last)

    first, first_run = process("first.h5")
    assert first["segment"] == [True] and first["stored"] >= 1
    second, second_run = process("second.h5")
    assert second["segment"] == [True] and second["stored"] == 0 and second["loaded"] == first["stored"]
    assert second_run["period"] == first_run["period"]
