"""The CPU compiler options of dynplate.runtime.xla_flags: added to XLA_FLAGS unless the user names the
flag, and in effect in a process that starts as scripts and the command line do (the program XLA
compiles is the one compiled with the flag given by hand, and another than the user's opposite choice)."""

import os
import subprocess
import sys

import pytest

from dynplate.runtime.xla_flags import FAST_COMPILE_FLAGS, VARIABLE, use_fast_cpu_compiler

# A small program's optimised HLO after the process's set-up (argv[1]): "float64" as a script starts,
# "cli" as a computing command does (a circle's Omega), "none" with XLA_FLAGS left as given.
PROGRAM = """
import sys
import jax
import jax.numpy as jnp
import dynplate
if sys.argv[1] == "float64":
    dynplate.enable_float64()
elif sys.argv[1] == "cli":
    from dynplate.cli import main
    main(["omega", "--shape", "circle", "--resolution", "2", "--json"])
jax.config.update("jax_enable_x64", True)
function = jax.jit(lambda x: jnp.sin(x) * jnp.cos(x[::-1]) + jnp.exp(x).sum())
print("HLO", function.lower(jnp.ones(64)).compile().as_text())
"""
# The user's opposite choice of every flag dynplate adds.
OPPOSITE = " ".join(f"{flag.split('=')[0]}=true" for flag in FAST_COMPILE_FLAGS)


def _optimised_program(setup: str, flags: str) -> str:
    environment = {**os.environ, VARIABLE: flags, "DYNPLATE_CACHE_DIR": "off"}
    done = subprocess.run(
        [sys.executable, "-c", PROGRAM, setup], env=environment, capture_output=True, text=True, check=True
    )
    return done.stdout.split("HLO", 1)[1]


def test_flags_are_added_once_and_the_users_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(VARIABLE, "--xla_force_host_platform_device_count=2")
    use_fast_cpu_compiler()
    use_fast_cpu_compiler()
    assert os.environ[VARIABLE].split() == ["--xla_force_host_platform_device_count=2", *FAST_COMPILE_FLAGS]
    monkeypatch.setenv(VARIABLE, OPPOSITE)
    use_fast_cpu_compiler()
    assert os.environ[VARIABLE] == OPPOSITE
    monkeypatch.delenv(VARIABLE)
    use_fast_cpu_compiler()
    assert os.environ[VARIABLE].split() == list(FAST_COMPILE_FLAGS)


def test_scripts_and_commands_compile_with_the_flags() -> None:
    by_hand = _optimised_program("none", " ".join(FAST_COMPILE_FLAGS))
    assert _optimised_program("float64", "") == by_hand
    assert _optimised_program("cli", "") == by_hand
    assert _optimised_program("float64", OPPOSITE) != by_hand
