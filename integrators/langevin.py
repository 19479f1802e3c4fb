"""Stochastic orientation trajectories of a Brownian platelet: the Langevin
equation

    dphi = Omega(phi) dt + sqrt(2 / Pe) dW,

Omega = -1/2 + (B/2) cos 2phi for a rigid platelet (B from the BIM), Omega*(phi) of the quasi-static
table for a flexible one (:class:`dynplate.suspension.fokker_planck.Drift`, evaluated as a trigonometric polynomial),

integrated with diffrax's ShARK (strong order 1.5 for additive noise, fixed step ``dt``) on a
``VirtualBrownianTree`` per realisation (keys split from one recorded seed, so a run is reproducible
to the bit), all realisations in one vmapped, compiled solve. Saved: phi (unwrapped, radians) of every
realisation at ``saves + 1`` equally spaced times, in the HDF5 group ``/brownian`` (datasets ``t``,
``phi`` (times x realisations), ``realisation``, with units and dimension scales), written chunk by
chunk so an interrupted run keeps the chunks done. Its statistics (:func:`path_statistics`) are those
of the Fokker-Planck solution (:mod:`dynplate.suspension.fokker_planck`) within their sampling error (tested).
"""

import math
import time
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.io.brownian_file import BLOCK_VALUES, BrownianPaths, BrownianWriter, path_statistics, read_brownian
from dynplate.numerics.trigonometric import TrigInterpolant
from dynplate.runtime.signals import interruption_name, terminate_as_interrupt
from dynplate.runtime.versions import versions
from dynplate.suspension.fokker_planck import Drift

BROWNIAN_TREE_TOLERANCE_FRACTION = 0.5  # the tree resolves the Brownian path to this fraction of dt


@eqx.filter_jit
def _paths(omega: TrigInterpolant, peclet, phi0s, keys, t_start, t_stop, dt: float, ts):
    """phi at ``ts`` of every realisation (one per key and start angle); ``dt`` static (it sets the
    depth of the Brownian trees)."""

    def one(key, phi0):
        drift = diffrax.ODETerm(lambda t, phi, args: omega(phi))
        noise = diffrax.VirtualBrownianTree(
            t_start,
            t_stop,
            tol=BROWNIAN_TREE_TOLERANCE_FRACTION * dt,
            shape=(),
            key=key,
            levy_area=diffrax.SpaceTimeLevyArea,
        )
        diffusion = diffrax.ControlTerm(lambda t, phi, args: jnp.sqrt(2.0 / peclet), noise)
        solution = diffrax.diffeqsolve(
            diffrax.MultiTerm(drift, diffusion),
            diffrax.ShARK(),
            t_start,
            t_stop,
            dt,
            phi0,
            saveat=diffrax.SaveAt(ts=ts),
            max_steps=None,
        )
        return solution.ys

    return jax.vmap(one)(keys, phi0s)


def saved_times(t_end: float, dt: float, saves: int) -> np.ndarray:
    """About ``saves`` + 1 equally spaced times from 0 to at most ``t_end``, each a whole number of steps
    ``dt`` from the start: a fixed-step SDE solve saved between its steps would interpolate the path
    (diffrax's local linear interpolation), which no Brownian path does."""
    stride = max(1, round(t_end / (saves * dt)))
    count = max(1, math.floor(t_end / (stride * dt) + 1e-9))
    return np.arange(count + 1) * (stride * dt)


def simulate_langevin(
    drift: Drift | float,
    peclet: float,
    path: str | Path,
    *,
    realisations: int = 256,
    t_end: float = 200.0,
    dt: float = 0.01,
    saves: int = 200,
    seed: int = 0,
    phi0: float = 0.0,
    chunks: int = 10,
    attributes: dict | None = None,
) -> BrownianPaths:
    """Integrate ``realisations`` Langevin paths of ``drift`` (a :class:`~dynplate.suspension.fokker_planck.Drift`, or a
    rigid platelet's B) to ``t_end`` and write them to ``path`` (HDF5, new file;
    :mod:`dynplate.io.brownian_file`) chunk by chunk (each chunk continues the paths from where the last
    one ended, with its own Brownian trees from keys split off the seed), committed after each. The
    paths are saved on the step grid (:func:`saved_times`: the last saved time is t_end rounded down
    to it, recorded as ``t_end``). An exception, Ctrl-C or SIGTERM is re-raised after the file records
    outcome ``failed`` or ``interrupted`` with every chunk done."""
    start = time.perf_counter()
    drift = drift if isinstance(drift, Drift) else Drift.rigid(drift)
    omega = TrigInterpolant(jnp.asarray(drift.cosines), jnp.asarray(drift.sines))
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"output file {str(path)!r} exists; choose another path or remove it")
    times = saved_times(t_end, dt, saves)
    saves = times.size - 1
    # at most BLOCK_VALUES values of phi a chunk: a million realisations stay within memory
    chunks = min(saves, max(chunks, math.ceil(saves * realisations / BLOCK_VALUES)))
    per_chunk = max(1, math.ceil(saves / chunks))
    keys = jax.random.split(jax.random.PRNGKey(seed), realisations * chunks).reshape(chunks, realisations, -1)
    described = {"bretherton": drift.bretherton} if drift.bretherton is not None else {}
    meta = {
        **described,
        "drift_cosines": [float(c) for c in drift.cosines],
        "drift_sines": [float(c) for c in drift.sines],
        "peclet": peclet,
        "realisations": realisations,
        "dt": dt,
        "seed": seed,
        "t_end": float(times[-1]),
        "solver": "diffrax.ShARK, VirtualBrownianTree (SpaceTimeLevyArea)",
        "phi0": phi0,
        **versions(),
        **(attributes or {}),
    }
    with BrownianWriter(path, meta, realisations) as writer, terminate_as_interrupt():
        current = jnp.full((realisations,), float(phi0))
        writer.append(times[:1], np.asarray(current)[None, :])
        writer.commit()
        done = 0
        try:
            for chunk in range(chunks):
                segment = times[done : min(done + per_chunk, saves) + 1]
                if segment.size < 2:
                    break
                phis = np.asarray(
                    _paths(
                        omega,
                        jnp.asarray(peclet),
                        current,
                        keys[chunk],
                        jnp.asarray(segment[0]),
                        jnp.asarray(segment[-1]),
                        dt,
                        jnp.asarray(segment[1:]),
                    )
                )
                writer.append(segment[1:], phis.T)
                current = jnp.asarray(phis[:, -1])
                done += segment.size - 1
                writer.commit()
        except KeyboardInterrupt as error:
            writer.set_attributes(
                {
                    "outcome": "interrupted",
                    "wall_time_s": time.perf_counter() - start,
                    "message": f"{interruption_name(error)} at t = {times[done]:g}",
                }
            )
            raise
        except Exception as error:
            writer.set_attributes(
                {
                    "outcome": "failed",
                    "wall_time_s": time.perf_counter() - start,
                    "message": f"{type(error).__name__} at t = {times[done]:g}: {error}",
                }
            )
            raise
        writer.set_attributes(
            {
                "outcome": "finished",
                "message": f"{realisations} realisations to t = {t_end:g}",
                "wall_time_s": time.perf_counter() - start,
            }
        )
    return read_brownian(path)


def simulate_brownian_scene(scene, path: str | Path) -> dict:
    """The scene's Langevin run (``[run] peclet``): the drift from the BIM (rigid) or the quasi-static
    table (flexible, :func:`dynplate.suspension.scene_drift.scene_drift`), paths to ``path``, and the summary: the
    paths' moments after a burn-in of t_end / 10 with their standard errors beside the Fokker-Planck
    values (:func:`dynplate.suspension.fokker_planck.fourier_solution`)."""
    from dynplate.core.scene import scene_to_toml
    from dynplate.suspension.fokker_planck import fourier_solution
    from dynplate.suspension.scene_drift import scene_drift

    run = scene.run
    drift = scene_drift(scene)
    described = {key: value for key, value in drift.record.items() if value is not None}
    saves = max(10, min(10000, round(run.t_end / max(run.brownian_dt, run.t_end / 2000))))
    result = simulate_langevin(
        drift.drift,
        run.peclet,
        path,
        realisations=run.realisations,
        t_end=run.t_end,
        dt=run.brownian_dt,
        saves=saves,
        seed=run.seed,
        phi0=run.phi0,
        chunks=scene.numerics.chunks if scene.numerics.chunks <= saves else saves,
        attributes={"scene_toml": scene_to_toml(scene), **described},
    )
    statistics = path_statistics(result, run.t_end / 10)
    density = fourier_solution(drift.drift, run.peclet)
    return {
        "outcome": "brownian",
        "file": str(path),
        "peclet": run.peclet,
        "bretherton": drift.record["bretherton"],
        "realisations": run.realisations,
        "seed": run.seed,
        **statistics,
        "fokker_planck": {key: value for key, value in density.record().items() if key.startswith("mean_")},
        "wall_time_s": result.attributes.get("wall_time_s"),
    }
