"""JAX's persistent compilation cache for the command line: where it lives, how it is keyed and when it
is invalidated.

- Location: ``$DYNPLATE_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/dynplate``, else
  ``~/.cache/dynplate``; inside it one folder per JAX and dynplate version (for example
  ``jax-0.10.2-dynplate-0.1.0``), so that upgrading either starts a fresh cache.
- Keys: JAX hashes every compiled program (the lowered module with its shapes, the compile options,
  the backend and the XLA flags). A change to dynplate's code that changes a program gives it a new
  key; an unchanged program is loaded instead of compiled, in the next process too.
- ``DYNPLATE_CACHE_DIR=off`` disables it; delete the folder to empty it.
- Stored programs: the same folder's ``programs/`` holds the traced and lowered programs of
  :mod:`dynplate.runtime.program_cache` (exported StableHLO, never executables; keyed on dynplate's source and
  the versions of the libraries it compiles with, so that a second process neither traces nor lowers
  them); ``DYNPLATE_PROGRAM_CACHE=off`` keeps them off disk, as the test suite does (a test that
  replaces a function inside a program must not load the program compiled without the replacement).

- Host callbacks: JAX never stores a program that calls back to Python, so enabling the cache also
  sets ``EQX_ON_ERROR=nan`` (unless set) before equinox is imported: equinox's runtime checks inside
  diffrax, such as its dt0 check in every trajectory segment, then need no callback.
Switched on only by the CLI entry point, never when the library is imported (STYLE.md).
"""

import importlib.metadata
import os
from pathlib import Path

OFF = "off"
PROGRAMS = "programs"  # the executables of dynplate.runtime.program_cache
EQUINOX_ERRORS = "EQX_ON_ERROR"  # "nan" here: equinox's checks without host callbacks (below)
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
    directory = cache_directory()
    if directory is None:
        return None
    # Equinox's runtime checks (diffrax's, inside our programs) return NaN instead of calling back to
    # the host: JAX never stores a program with a host callback, and diffrax's dt0 check put one in
    # every trajectory segment, which the direct mode then compiled again in every process (9.5 s).
    # Our runs pass throw=False and treat non-finite results as failures with a message. Equinox reads
    # it when first imported: the command line calls this before anything imports it.
    os.environ.setdefault(EQUINOX_ERRORS, "nan")
    import jax

    from dynplate.runtime.program_cache import enable_program_cache

    directory.mkdir(parents=True, exist_ok=True)
    programs = os.environ.get(PROGRAM_SWITCH, "").strip().lower() != OFF
    enable_program_cache(directory / PROGRAMS if programs else None)
    jax.config.update("jax_compilation_cache_dir", str(directory))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return directory
