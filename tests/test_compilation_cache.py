"""The persistent compilation cache (dynplate.compilation_cache): a second process compiles nothing
new, the folder is named by the JAX and dynplate versions, and a changed program gets a new entry."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax

import dynplate
from dynplate.compilation_cache import cache_directory

OMEGA = [sys.executable, "-m", "dynplate.cli", "omega", "--shape", "circle", "--resolution", "2", "--json"]
PROGRAM = """
import sys
import jax
from dynplate.compilation_cache import enable_compilation_cache
enable_compilation_cache()
jax.config.update("jax_enable_x64", True)
print(jax.jit(lambda x: x * float(sys.argv[1]))(2.0))
"""


def run(command: list[str], cache: Path) -> str:
    environment = {**os.environ, "DYNPLATE_CACHE_DIR": str(cache)}
    done = subprocess.run(command, capture_output=True, text=True, env=environment, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def entries(cache: Path) -> set[str]:
    return {str(path.relative_to(cache)) for path in cache.rglob("*") if path.is_file()}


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
