"""Programs kept on disk between processes as exported StableHLO: a later process neither traces nor
lowers the Python function again.

JAX's persistent compilation cache (:mod:`dynplate.runtime.compilation_cache`) spares a second process XLA's
compilation, but not the tracing and lowering that come before it: for a flexible coupled map 0.7 s
tracing and 0.4 s lowering, in every process, for every program. A function wrapped by
:func:`persistent_jit` behaves as ``jax.jit`` (same ``static_argnames``); once :func:`enable_program_cache` has named a
folder (the command line does, with the compilation cache), its first trace for an argument signature
is exported (``jax.export``, serialised StableHLO) and stored there, and a later process deserialises
it and compiles it through the usual compilation cache: the coupled map's first call in a new process
takes 0.3 s instead of 1.9 s (measured). The stored form is the lowered program, never an executable:
on CPU a serialised executable that the compilation cache had served is incomplete (loaded in the next
process it fails, a fusion "not found"), which is why this module does not store executables.

Key (sha256): the source of every ``.py`` file of the dynplate and integrators packages, the function's module
and qualified name, the versions of dynplate, JAX, jaxlib, diffrax, equinox, lineax, optimistix, NumPy, SciPy
and h5py and the ``EQX_ON_ERROR`` switch (:mod:`dynplate.runtime.versions`), the backend and device kind, the
float64 switch, the arguments' pytree structure (with every static field), the static arguments (pickled) and
each array argument's shape and dtype. Changing any source file or JAX gives every program a new key, so a
program of other code or libraries is never loaded (tested); the folder sits inside the compilation cache's
versioned one (``programs/``) and is deleted with it. A file that cannot be read is traced again and
rewritten; a program that cannot be exported (a host callback inside) or whose static arguments cannot be
pickled is compiled in memory only (and not tried again in that process). Export's check that every custom
call keeps cross-version compatibility is switched off for the LAPACK calls (``UNGUARANTEED_LAPACK``): the key
pins the jaxlib that lowered the program. Calls under a trace (inside another jitted function) and every call
while no folder is set go to the plain jitted function.
"""

import hashlib
import inspect
import os
import pickle
import tempfile
import threading
import weakref
from collections.abc import Callable
from concurrent.futures import Future
from functools import cache
from pathlib import Path

import jax
import numpy as np

_directory: Path | None = None
# LAPACK calls without JAX's cross-version compatibility guarantee, which export refuses unless told
# (QR in lineax's solves inside diffrax's event root find, SVD in least squares, ...): the key pins
# jaxlib and the backend, so a stored program is only ever run by the jaxlib that lowered it.
UNGUARANTEED_LAPACK = tuple(
    f"lapack_d{name}_ffi"
    for name in (
        "geqrf",
        "geqp3",
        "orgqr",
        "ormqr",
        "gesdd",
        "gesvd",
        "syevd",
        "geev",
        "gees",
        "gehrd",
        "sytrd",
        "getrf",
        "potrf",
        "trsm",
    )
)
# Programs exported and stored, and loaded from disk, in this process (what the tests read).
statistics = {"stored": 0, "loaded": 0}
_instances: "weakref.WeakSet[PersistentProgram]" = weakref.WeakSet()


def enable_program_cache(directory: Path | None) -> None:
    """Store and load programs in ``directory`` (None: off, the plain jitted functions)."""
    global _directory
    _directory = None if directory is None else Path(directory)
    if _directory is not None:
        _directory.mkdir(parents=True, exist_ok=True)


SOURCE_PACKAGES = ("dynplate", "integrators")
SOURCE_ROOT = Path(__file__).resolve().parents[2]  # dynplate/runtime/program_cache.py -> what holds both


def source_files() -> list[Path]:
    """Every .py file of the dynplate and integrators packages (what a program's key holds)."""
    return [path for package in SOURCE_PACKAGES for path in sorted((SOURCE_ROOT / package).rglob("*.py"))]


@cache
def source_hash() -> str:
    """sha256 of every .py file of the dynplate and integrators packages (paths and contents)."""
    digest = hashlib.sha256()
    for path in source_files():
        digest.update(str(path.relative_to(SOURCE_ROOT)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _environment() -> tuple:
    from dynplate.runtime.versions import switches, versions

    device = jax.devices()[0]
    return (
        source_hash(),
        tuple(sorted(versions().items())),
        tuple(sorted(switches().items())),
        jax.default_backend(),
        device.device_kind,
        bool(jax.config.jax_enable_x64),
    )


def _leaf_signature(leaf) -> tuple:
    if isinstance(leaf, (bool, int, float, complex)):
        return ("python", type(leaf).__name__)
    return (tuple(np.shape(leaf)), np.dtype(leaf.dtype).str)


class PersistentProgram:
    """``jax.jit(fun, static_argnames=...)`` whose traced programs persist on disk (module docstring);
    ``filtered``: ``equinox.filter_jit(fun)`` instead, every argument leaf that is not an array static
    (functions, switches, Python numbers) and part of the key."""

    def __init__(self, fun: Callable, static_argnames: tuple[str, ...] = (), filtered: bool = False):
        self._fun = fun
        self._static_argnames = tuple(static_argnames)
        self._filtered = filtered
        self._jitted = _equinox().filter_jit(fun) if filtered else jax.jit(fun, static_argnames=self._static_argnames)
        self._signature = inspect.signature(fun)
        self._programs: dict[tuple, Future] = {}  # signature -> its program (None: not exportable)
        self._lock = threading.Lock()
        self.__wrapped__ = fun
        self.__doc__ = fun.__doc__
        _instances.add(self)

    def forget(self) -> None:
        """Drop the compiled programs this instance holds (loaded again from disk at the next call)."""
        with self._lock:
            self._programs.clear()

    def __call__(self, *args, **kwargs):
        prepared = self._prepared(args, kwargs)
        if prepared is None:
            return self._jitted(*args, **kwargs)
        program, leaves = prepared
        return program(*leaves)

    def warm(self, *args, **kwargs) -> None:
        """Load (or export) and compile the program for these arguments without running it: a later
        call with arguments of the same signature starts at once (a body assembled in a background
        thread warms its solves there). Without a program folder it does nothing (the plain jitted
        function compiles at its first call)."""
        self._prepared(args, kwargs)

    def _prepared(self, args: tuple, kwargs: dict) -> tuple[Callable, list] | None:
        """The stored program for the arguments and their array leaves, or None where the plain jitted
        function runs them (no folder, under a trace, not storable, not exportable)."""
        if _directory is None:
            return None
        split = self._split(args, kwargs)
        if split is None:
            return None
        signature, treedef, statics, leaves = split
        program = self._program(signature, treedef, statics, leaves)
        return None if program is None else (program, leaves)

    def signature(self, *args, **kwargs) -> tuple | None:
        """The key a call with these arguments finds its program under (the arguments' tree, their
        static part and the shapes and dtypes of their array leaves), computed without tracing; None
        where no program would be stored (under a trace, or arguments that do not pickle)."""
        split = self._split(args, kwargs)
        return None if split is None else split[0]

    def _split(self, args: tuple, kwargs: dict) -> tuple | None:
        """(signature, tree, static arguments, array leaves) of a call, or None (see :meth:`signature`)."""
        bound = self._signature.bind(*args, **kwargs)
        bound.apply_defaults()
        if self._filtered:  # the non-array leaves travel in ``statics``, combined again in the program
            eqx = _equinox()
            dynamic, statics = eqx.partition(dict(bound.arguments), eqx.is_array)
        else:
            statics = {name: bound.arguments[name] for name in self._static_argnames}
            dynamic = {name: value for name, value in bound.arguments.items() if name not in statics}
        leaves, treedef = jax.tree_util.tree_flatten(dynamic)
        if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
            return None
        try:
            static_key = pickle.dumps(statics)
        except (pickle.PicklingError, AttributeError, TypeError):  # not storable
            return None
        return (treedef, static_key, tuple(_leaf_signature(x) for x in leaves)), treedef, statics, leaves

    def _program(self, signature, treedef, statics: dict, leaves: list) -> Callable | None:
        """The program of ``signature``, loaded or exported once per process: a thread that asks for it
        while another loads it waits for that load (threads load programs of other signatures, such as a
        finer rung's, side by side)."""
        with self._lock:
            future = self._programs.get(signature)
            loads = future is None
            if loads:
                future = self._programs[signature] = Future()
        if loads:
            try:
                future.set_result(self._load_or_export(signature, treedef, statics, leaves))
            except BaseException as error:
                future.set_exception(error)
        return future.result()

    def lower(self, *args, **kwargs):
        """The jitted function's lowering (what would be exported), for inspection."""
        return self._jitted.lower(*args, **kwargs)

    def key(self, signature) -> str:
        """The file name of the program for an argument signature (module docstring)."""
        identity = (self._fun.__module__, self._fun.__qualname__, _environment(), signature)
        return hashlib.sha256(pickle.dumps(identity)).hexdigest()

    def _load_or_export(self, signature, treedef, statics: dict, leaves: list) -> Callable | None:
        from jax import export

        path = _directory / f"{self.key(signature)}.stablehlo"
        if path.exists():
            try:
                serialized, skeleton = pickle.loads(path.read_bytes())
                program = _structured(export.deserialize(bytearray(serialized)), skeleton, leaves)
                statistics["loaded"] += 1
                return program
            except Exception:  # unreadable or truncated: trace it again and rewrite it
                pass
        fun, output = self._fun, {}

        def flat(*values):
            dynamic = jax.tree_util.tree_unflatten(treedef, values)
            arguments = _equinox().combine(dynamic, statics) if self._filtered else {**dynamic, **statics}
            leaves_out, output["tree"] = jax.tree_util.tree_flatten(fun(**arguments))
            return leaves_out

        try:
            checks = [export.DisabledSafetyCheck.custom_call(target) for target in UNGUARANTEED_LAPACK]
            exported = export.export(jax.jit(flat), disabled_checks=checks)(*leaves)
            serialized = exported.serialize()
        except Exception:  # e.g. a host callback, which export refuses
            return None
        # The output's structure travels as a pytree of leaf indices: a pickled PyTreeDef of
        # equinox modules does not unpickle, their instances do.
        skeleton = jax.tree_util.tree_unflatten(output["tree"], list(range(output["tree"].num_leaves)))
        _write_atomically(path, pickle.dumps((bytes(serialized), skeleton)))
        statistics["stored"] += 1
        return _structured(exported, skeleton, leaves)


def forget_programs() -> None:
    """Drop the compiled programs of every :class:`PersistentProgram` (dynplate.runtime.memory_maps)."""
    for program in list(_instances):
        program.forget()


def _equinox():
    """equinox, imported on first use: importing this module must not import it, since the command
    line sets EQX_ON_ERROR before equinox is first imported (:mod:`dynplate.runtime.compilation_cache`)."""
    import equinox

    return equinox


def _structured(exported, skeleton, leaves: list) -> Callable:
    """The exported flat program compiled for the leaves' shapes (through the compilation cache),
    returning the output pytree that ``skeleton`` has the shape of."""
    tree = jax.tree_util.tree_structure(skeleton)
    compiled = jax.jit(exported.call).lower(*leaves).compile()
    return lambda *values: jax.tree_util.tree_unflatten(tree, compiled(*values))


def persistent_jit(fun: Callable | None = None, *, static_argnames: tuple[str, ...] | str = ()):
    """Decorator (bare or with ``static_argnames``): a :class:`PersistentProgram` with ``jax.jit``'s
    semantics."""
    names = (static_argnames,) if isinstance(static_argnames, str) else tuple(static_argnames)
    if fun is None:
        return lambda f: PersistentProgram(f, names)
    return PersistentProgram(fun, names)


def persistent_filter_jit(fun: Callable) -> PersistentProgram:
    """Decorator: a :class:`PersistentProgram` with ``equinox.filter_jit``'s semantics (arrays traced,
    everything else static), for functions of modules that hold callables (a trajectory's system)."""
    return PersistentProgram(fun, filtered=True)


def _write_atomically(path: Path, data: bytes) -> None:
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".writing-")
    with os.fdopen(handle, "wb") as file:
        file.write(data)
    os.replace(temporary, path)
