"""Compiled programs kept on disk between processes: each process loads an executable instead of
tracing and lowering the Python function again.

JAX's persistent compilation cache (:mod:`dynplate.compilation_cache`) spares a second process XLA's
compilation, but not the tracing and lowering that come before it: about 1.1 s for a flexible coupled
map (0.7 s tracing, 0.4 s lowering; loading its executable takes 0.6 s), repeated for every program in
every process. A function wrapped by :func:`persistent_jit` behaves as ``jax.jit`` (same
``static_argnames``); once :func:`enable_program_cache` has named a folder (the command line does,
with the compilation cache), its first compilation for an argument signature is stored there as the
compiled executable (``jax.experimental.serialize_executable``), and later processes load it.

Key (sha256): the source of every ``.py`` file of the dynplate and integrators packages, the
function's module and qualified name, the JAX and jaxlib versions, the backend and device kind, the
float64 switch, the arguments' pytree structure (with every static field), the static arguments and
each array argument's shape and dtype. Changing any source file or JAX gives every program a new key,
so an executable of other code is never loaded (tested); the folder sits inside the compilation
cache's versioned one (``programs/``) and is deleted with it. A file that cannot be read or loaded is
compiled again and rewritten. Calls under a trace (inside another jitted function) and every call
while no folder is set go to ``jax.jit`` itself.
"""

import hashlib
import inspect
import os
import pickle
import tempfile
from collections.abc import Callable
from functools import cache
from pathlib import Path

import jax
import numpy as np

_directory: Path | None = None
# Programs compiled and stored, and loaded from disk, in this process (what the tests read).
statistics = {"compiled": 0, "loaded": 0}


def enable_program_cache(directory: Path | None) -> None:
    """Store and load executables in ``directory`` (None: off, plain ``jax.jit``)."""
    global _directory
    _directory = None if directory is None else Path(directory)
    if _directory is not None:
        _directory.mkdir(parents=True, exist_ok=True)


@cache
def source_hash() -> str:
    """sha256 of every .py file of the dynplate and integrators packages (paths and contents)."""
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parent.parent
    for package in ("dynplate", "integrators"):
        for path in sorted((root / package).rglob("*.py")):
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _environment() -> tuple:
    import jaxlib

    device = jax.devices()[0]
    return (source_hash(), jax.__version__, jaxlib.__version__, jax.default_backend(), device.device_kind,
            bool(jax.config.jax_enable_x64))


def _leaf_signature(leaf) -> tuple:
    if isinstance(leaf, (bool, int, float, complex)):
        return ("python", type(leaf).__name__)
    return (tuple(np.shape(leaf)), np.dtype(leaf.dtype).str)


class PersistentProgram:
    """``jax.jit(fun, static_argnames=...)`` whose executables persist on disk (module docstring)."""

    def __init__(self, fun: Callable, static_argnames: tuple[str, ...] = ()):
        self._fun = fun
        self._static_argnames = tuple(static_argnames)
        self._jitted = jax.jit(fun, static_argnames=self._static_argnames)
        self._signature = inspect.signature(fun)
        self._programs: dict = {}
        self.__wrapped__ = fun
        self.__doc__ = fun.__doc__

    def __call__(self, *args, **kwargs):
        if _directory is None:
            return self._jitted(*args, **kwargs)
        bound = self._signature.bind(*args, **kwargs)
        bound.apply_defaults()
        statics = {name: bound.arguments[name] for name in self._static_argnames}
        dynamic = {name: value for name, value in bound.arguments.items() if name not in statics}
        leaves, treedef = jax.tree_util.tree_flatten(dynamic)
        if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
            return self._jitted(*args, **kwargs)
        signature = (treedef, tuple(sorted(statics.items())), tuple(_leaf_signature(x) for x in leaves))
        program = self._programs.get(signature)
        if program is None:
            program = self._load_or_compile(signature, treedef, statics, leaves)
            self._programs[signature] = program
        return program(*leaves)

    def key(self, signature) -> str:
        """The file name of the executable for an argument signature (module docstring)."""
        identity = (self._fun.__module__, self._fun.__qualname__, _environment(), signature)
        return hashlib.sha256(pickle.dumps(identity)).hexdigest()

    def _load_or_compile(self, signature, treedef, statics: dict, leaves: list):
        from jax.experimental.serialize_executable import deserialize_and_load, serialize

        path = _directory / f"{self.key(signature)}.executable"
        if path.exists():
            try:
                payload, in_tree, out_tree, skeleton = pickle.loads(path.read_bytes())
                _initialize_lapack()
                program = _structured(deserialize_and_load(payload, in_tree, out_tree), skeleton)
                statistics["loaded"] += 1
                return program
            except Exception:  # unreadable or from an incompatible runtime: compile it again
                pass
        fun, output = self._fun, {}

        def flat(*values):
            leaves_out, output["tree"] = jax.tree_util.tree_flatten(
                fun(**jax.tree_util.tree_unflatten(treedef, values), **statics))
            return leaves_out

        compiled = jax.jit(flat).lower(*leaves).compile()
        # The output's structure travels as a pytree of leaf indices: a pickled PyTreeDef of
        # equinox modules does not unpickle, their instances do.
        skeleton = jax.tree_util.tree_unflatten(output["tree"], list(range(output["tree"].num_leaves)))
        statistics["compiled"] += 1
        _write_atomically(path, pickle.dumps((*serialize(compiled), skeleton)))
        return _structured(compiled, skeleton)


def _structured(compiled, skeleton) -> Callable:
    """The compiled flat program returning the output pytree that ``skeleton`` has the shape of."""
    tree = jax.tree_util.tree_structure(skeleton)
    return lambda *values: jax.tree_util.tree_unflatten(tree, compiled(*values))


def persistent_jit(fun: Callable | None = None, *, static_argnames: tuple[str, ...] | str = ()):
    """Decorator (bare or with ``static_argnames``) making a :class:`PersistentProgram`."""
    names = (static_argnames,) if isinstance(static_argnames, str) else tuple(static_argnames)
    if fun is None:
        return lambda f: PersistentProgram(f, names)
    return PersistentProgram(fun, names)


@cache
def _initialize_lapack() -> None:
    """Point jaxlib's LAPACK kernels at their implementations, as lowering a linear-algebra operation
    does: an executable loaded without any lowering in the process calls them uninitialised
    (a crash). ``jax.export`` does the same before running a deserialised program."""
    from jax._src.lax import linalg

    linalg.initialize_lapack()


def _write_atomically(path: Path, data: bytes) -> None:
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".writing-")
    with os.fdopen(handle, "wb") as file:
        file.write(data)
    os.replace(temporary, path)
