"""JAX's persistent compilation cache for the command line: where it lives, how it is keyed and when it
is invalidated.

- Location: ``$DYNPLATE_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/dynplate``, else
  ``~/.cache/dynplate``; inside it one folder per JAX and dynplate version (for example
  ``jax-0.10.2-dynplate-0.1.0``), so that upgrading either starts a fresh cache.
- Keys: JAX hashes every compiled program (the lowered module with its shapes, the compile options,
  the backend and the XLA flags). A change to dynplate's code that changes a program gives it a new
  key; an unchanged program is loaded instead of compiled, in the next process too.
- ``DYNPLATE_CACHE_DIR=off`` disables it; delete the folder to empty it.
- Executables: the same folder's ``programs/`` holds the compiled executables of
  :mod:`dynplate.program_cache` (keyed on dynplate's source and JAX, so that a second process neither
  traces nor lowers them); ``DYNPLATE_PROGRAM_CACHE=off`` keeps them off disk, as the test suite
  does (a test that replaces a function inside a program must not load the program compiled without
  the replacement).

Switched on only by the CLI entry point, never when the library is imported (STYLE.md).
"""

import importlib.metadata
import os
from pathlib import Path

OFF = "off"
PROGRAMS = "programs"  # the executables of dynplate.program_cache
PROGRAM_SWITCH = "DYNPLATE_PROGRAM_CACHE"  # "off": the executables stay off disk (the tests set it)


def cache_directory() -> Path | None:
    """The versioned cache folder, or None when ``DYNPLATE_CACHE_DIR=off``."""
    import jax

    setting = os.environ.get("DYNPLATE_CACHE_DIR", "")
    if setting.strip().lower() == OFF:
        return None
    if setting:
        base = Path(setting).expanduser()
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "dynplate"
    return base / f"jax-{jax.__version__}-dynplate-{importlib.metadata.version('dynplate')}"


def enable_compilation_cache() -> Path | None:
    """Point JAX's persistent cache at :func:`cache_directory` and cache every program (the default
    thresholds skip programs that compile in under a second, most of ours); returns the folder."""
    import jax

    from .program_cache import enable_program_cache

    directory = cache_directory()
    if directory is None:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    programs = os.environ.get(PROGRAM_SWITCH, "").strip().lower() != OFF
    enable_program_cache(directory / PROGRAMS if programs else None)
    jax.config.update("jax_compilation_cache_dir", str(directory))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return directory
