"""Stochastic orientation trajectories of a Brownian platelet (issue 12, item 2): the Langevin
equation

    dphi = Omega(phi) dt + sqrt(2 / Pe) dW,

Omega = -1/2 + (B/2) cos 2phi for a rigid platelet (B from the BIM), Omega*(phi) of the quasi-static
table for a flexible one (:class:`dynplate.brownian.Drift`, evaluated as a trigonometric polynomial),

integrated with diffrax's ShARK (strong order 1.5 for additive noise, fixed step ``dt``) on a
``VirtualBrownianTree`` per realisation (keys split from one recorded seed, so a run is reproducible
to the bit), all realisations in one vmapped, compiled solve. Saved: phi (unwrapped, radians) of every
realisation at ``saves + 1`` equally spaced times, in the HDF5 group ``/brownian`` (datasets ``t``,
``phi`` (times x realisations), ``realisation``, with units and dimension scales), written chunk by
chunk so an interrupted run keeps the chunks done. Its statistics (:func:`path_statistics`) are those
of the Fokker-Planck solution (:mod:`dynplate.brownian`) within their sampling error (tested).
"""

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import diffrax
import equinox as eqx
import h5py
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.brownian import Drift
from dynplate.trigonometric import TrigInterpolant

BROWNIAN_TREE_TOLERANCE_FRACTION = 0.5  # the tree resolves the Brownian path to this fraction of dt


@eqx.filter_jit
def _paths(omega: TrigInterpolant, peclet, phi0s, keys, t_start, t_stop, dt: float, ts):
    """phi at ``ts`` of every realisation (one per key and start angle); ``dt`` static (it sets the
    depth of the Brownian trees)."""
    def one(key, phi0):
        drift = diffrax.ODETerm(lambda t, phi, args: omega(phi))
        noise = diffrax.VirtualBrownianTree(t_start, t_stop, tol=BROWNIAN_TREE_TOLERANCE_FRACTION * dt,
                                            shape=(), key=key, levy_area=diffrax.SpaceTimeLevyArea)
        diffusion = diffrax.ControlTerm(lambda t, phi, args: jnp.sqrt(2.0 / peclet), noise)
        solution = diffrax.diffeqsolve(diffrax.MultiTerm(drift, diffusion), diffrax.ShARK(), t_start, t_stop,
                                       dt, phi0, saveat=diffrax.SaveAt(ts=ts), max_steps=None)
        return solution.ys

    return jax.vmap(one)(keys, phi0s)


@dataclass(frozen=True)
class LangevinRun:
    t: np.ndarray
    phi: np.ndarray  # (times, realisations), unwrapped
    attributes: dict


def simulate_langevin(drift: Drift | float, peclet: float, path: str | Path, *, realisations: int = 256,
                      t_end: float = 200.0, dt: float = 0.01, saves: int = 200, seed: int = 0,
                      phi0: float = 0.0, chunks: int = 10, attributes: dict | None = None) -> LangevinRun:
    """Integrate ``realisations`` Langevin paths of ``drift`` (a :class:`~dynplate.brownian.Drift`, or a
    rigid platelet's B) to ``t_end`` and write them to ``path`` (HDF5, new file) chunk by chunk (each
    chunk continues the paths from where the last one ended, with its own Brownian trees from keys
    split off the seed)."""
    start = time.perf_counter()
    drift = drift if isinstance(drift, Drift) else Drift.rigid(drift)
    omega = TrigInterpolant(jnp.asarray(drift.cosines), jnp.asarray(drift.sines))
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"output file {str(path)!r} exists; choose another path or remove it")
    times = np.linspace(0.0, t_end, saves + 1)
    per_chunk = max(1, math.ceil(saves / chunks))
    keys = jax.random.split(jax.random.PRNGKey(seed), realisations * chunks).reshape(chunks, realisations, -1)
    described = {"bretherton": drift.bretherton} if drift.bretherton is not None else {}
    meta = {**described, "drift_cosines": drift.cosines, "drift_sines": drift.sines, "peclet": peclet, "realisations": realisations, "dt": dt,
            "seed": seed, "solver": "diffrax.ShARK, VirtualBrownianTree (SpaceTimeLevyArea)",
            "phi0": phi0, "outcome": "running", **(attributes or {})}
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w-") as file:
        group = file.create_group("brownian")
        group.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        group.create_dataset("realisation", data=np.arange(realisations))
        group.create_dataset("phi", shape=(0, realisations), maxshape=(None, realisations), dtype="f8",
                             chunks=(64, realisations))
        for name, units, long_name in (
                ("t", "1", "time t times the shear rate"),
                ("realisation", "1", "index of the Langevin realisation"),
                ("phi", "rad", "orientation phi (unwrapped) of each realisation")):
            group[name].attrs.update(units=units, long_name=long_name)
        group["t"].make_scale("t")
        group["realisation"].make_scale("realisation")
        group["phi"].dims[0].attach_scale(group["t"])
        group["phi"].dims[1].attach_scale(group["realisation"])
        file.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list)) else v) for k, v in meta.items()})
        current = jnp.full((realisations,), float(phi0))
        _append(group, times[:1], np.asarray(current)[None, :])
        done = 0
        for chunk in range(chunks):
            segment = times[done: min(done + per_chunk, saves) + 1]
            if segment.size < 2:
                break
            phis = np.asarray(_paths(omega, jnp.asarray(peclet), current, keys[chunk],
                                     jnp.asarray(segment[0]), jnp.asarray(segment[-1]), dt,
                                     jnp.asarray(segment[1:])))
            _append(group, segment[1:], phis.T)
            current = jnp.asarray(phis[:, -1])
            done += segment.size - 1
            file.flush()
        file.attrs.update(outcome="finished", message=f"{realisations} realisations to t = {t_end:g}",
                          wall_time_s=time.perf_counter() - start)
    with h5py.File(path, "r") as file:
        return LangevinRun(file["brownian/t"][...], file["brownian/phi"][...],
                           {k: v for k, v in file.attrs.items()})


def _append(group: h5py.Group, t: np.ndarray, phi: np.ndarray) -> None:
    rows = group["t"].shape[0]
    group["t"].resize((rows + t.size,))
    group["t"][rows:] = t
    group["phi"].resize((rows + t.size, group["phi"].shape[1]))
    group["phi"][rows:] = phi


def path_statistics(run: LangevinRun, burn_in: float) -> dict:
    """Moments over the saved times after ``burn_in`` and all realisations, with their standard errors
    from the realisations' own means (independent paths), and the mean rotation rate."""
    after = run.t >= burn_in
    phi = run.phi[after]
    out = {}
    for name, values in (("mean_cos_2phi", np.cos(2 * phi)), ("mean_sin_2phi", np.sin(2 * phi)),
                         ("mean_cos_4phi", np.cos(4 * phi)), ("mean_sin_4phi", np.sin(4 * phi))):
        per_path = values.mean(axis=0)
        out[name] = float(per_path.mean())
        out[name + "_error"] = float(per_path.std(ddof=1) / math.sqrt(per_path.size))
    span = run.t[after][-1] - run.t[after][0]
    rates = (phi[-1] - phi[0]) / span
    out["mean_rotation_rate"] = float(rates.mean())
    out["mean_rotation_rate_error"] = float(rates.std(ddof=1) / math.sqrt(rates.size))
    return out


def simulate_brownian_scene(scene, path: str | Path) -> dict:
    """The scene's Langevin run (``[run] peclet``): the drift from the BIM (rigid) or the quasi-static
    table (flexible, :func:`dynplate.suspension.scene_drift`), paths to ``path``, and the summary: the
    paths' moments after a burn-in of t_end / 10 with their standard errors beside the Fokker-Planck
    values (:func:`dynplate.brownian.fourier_solution`)."""
    from dynplate.brownian import fourier_solution
    from dynplate.scene import scene_to_toml
    from dynplate.suspension import scene_drift

    run = scene.run
    drift = scene_drift(scene)
    described = {key: value for key, value in drift.record.items() if value is not None}
    saves = max(10, min(10000, round(run.t_end / max(run.brownian_dt, run.t_end / 2000))))
    result = simulate_langevin(drift.drift, run.peclet, path, realisations=run.realisations, t_end=run.t_end,
                               dt=run.brownian_dt, saves=saves, seed=run.seed, phi0=run.phi0,
                               chunks=scene.numerics.chunks if scene.numerics.chunks <= saves else saves,
                               attributes={"scene_toml": scene_to_toml(scene), **described})
    statistics = path_statistics(result, run.t_end / 10)
    density = fourier_solution(drift.drift, run.peclet)
    return {"outcome": "brownian", "file": str(path), "peclet": run.peclet,
            "bretherton": drift.record["bretherton"], "realisations": run.realisations, "seed": run.seed,
            **statistics,
            "fokker_planck": {key: value for key, value in density.record().items()
                              if key.startswith("mean_")},
            "wall_time_s": result.attributes.get("wall_time_s")}
