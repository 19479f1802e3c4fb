"""A sweep's results as an xarray Dataset (one dimension per axis, the variables of every task, units
and long names, the sweep's definition in the attributes), written atomically as NetCDF and read back
for a re-run.
"""

import json
import os
from pathlib import Path

import numpy as np

from dynplate.core.validation import ParameterError
from dynplate.sweeps.definition import Sweep

FLOAT_VARIABLES = (
    "phi_c",
    "period",
    "bretherton",
    "omega",
    "deflection",
    "critical_slip",
    "critical_slip_over_b",
    "revolutions",
    "error_estimate",
    "wall_time_s",
)


STRING_VARIABLES = ("outcome", "message", "point_key")


def empty_results(sweep: Sweep) -> dict:
    shape = sweep.shape
    return {
        **{name: np.full(shape, np.nan) for name in FLOAT_VARIABLES},
        **{name: np.full(shape, "", dtype=object) for name in STRING_VARIABLES},
    }


def results_dataset(sweep: Sweep, arrays: dict):
    import xarray as xr

    from dynplate.runtime.versions import dynplate_version

    dims = list(sweep.axes)
    coords = {key: np.asarray(values) for key, values in sweep.axes.items()}
    data_vars = {name: (dims, values) for name, values in arrays.items()}
    attrs = {
        "sweep_toml": sweep.definition,
        "base_scene": json.dumps(sweep.base),
        "task": sweep.task,
        "dynplate_version": dynplate_version(),
        "axes": json.dumps(dims),
        "Conventions": "CF-1.8",
        "title": f"dynplate sweep ({sweep.task}) over {', '.join(dims)}",
    }
    dataset = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    for name, (units, long_name) in DESCRIPTIONS.items():
        if name in dataset:
            dataset[name].attrs.update(units=units, long_name=long_name)
    return dataset


DESCRIPTIONS = {
    "phi_c": ("rad", "stable angle phi_c"),
    "period": ("1", "full-revolution period times the shear rate"),
    "bretherton": ("1", "effective Bretherton parameter B of the flat rigid body"),
    "omega": ("1", "Omega at run.phi0 over the shear rate"),
    "deflection": ("1", "deflection n0(-1) in units of a"),
    "critical_slip": ("1", "critical slip length lambda_c / a"),
    "critical_slip_over_b": ("1", "critical slip length lambda_c / b"),
    "revolutions": ("1", "full revolutions completed"),
    "error_estimate": ("1", "estimated relative error of the headline result"),
    "wall_time_s": ("s", "wall time of the point"),
    "outcome": ("", "aligned, tumbling, converged, incomplete or failed ('' = not run)"),
    "message": ("", "what happened at the point"),
    "point_key": ("", "hash of the point's task, scene and dynplate version (what a re-run compares)"),
}


def write_results(dataset, out: Path) -> None:
    """OUT replaced atomically by the dataset, from a temporary name unique to this process."""
    partial = out.with_name(f".{out.name}.{os.getpid()}.writing")
    dataset.to_netcdf(partial, engine="h5netcdf", invalid_netcdf=False)
    os.replace(partial, out)


def results_so_far(sweep: Sweep, out: Path) -> dict:
    """The arrays of the points already in OUT (a re-run of the same sweep file), else empty ones."""
    arrays = empty_results(sweep)
    if not out.exists():
        return arrays
    import xarray as xr

    try:
        with xr.open_dataset(out, engine="h5netcdf") as previous:
            recorded = previous.attrs.get("sweep_toml")
            if recorded != sweep.definition:
                raise ParameterError(
                    f"-o {str(out)!r} holds another sweep (its sweep_toml differs); give "
                    "another output file or remove it"
                )
            for name in arrays:
                if name in previous:
                    arrays[name] = previous[name].values.astype(arrays[name].dtype)
    except (OSError, ValueError) as error:
        raise ParameterError(f"-o {str(out)!r} exists but is not a sweep file ({error})") from None
    return arrays
