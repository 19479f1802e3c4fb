"""The result of a command: its fields (what ``--json`` prints) as attributes and as a mapping."""

from collections.abc import Iterator, Mapping

from dynplate.io.json_records import json_safe


class Result(Mapping):
    """A command's result (final class): ``result.omega`` or ``result["omega"]``, ``to_dict()`` for
    the JSON-ready dict, ``to_dataset(key)`` for a tabular field (a sweep of lists) as an xarray
    Dataset, ``to_dataset()`` of a sweep for its NetCDF file. ``ok``: no ``converged`` false and no
    failed or interrupted outcome (what the command line's exit status 0 means)."""

    def __init__(self, command: str, fields: dict):
        self._command = command
        self._fields = dict(fields)

    def __getattr__(self, name: str):
        fields = self.__dict__.get("_fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(
            f"the {self.__dict__.get('_command', '?')} result has no field {name!r}; its fields: {', '.join(fields)}"
        )

    def __getitem__(self, key: str):
        return self._fields[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._fields)

    def __len__(self) -> int:
        return len(self._fields)

    def __repr__(self) -> str:
        shown = ", ".join(f"{key}={value!r}" for key, value in list(self._fields.items())[:6])
        return f"Result({self._command}: {shown}{', ...' if len(self._fields) > 6 else ''})"

    @property
    def ok(self) -> bool:
        return self._fields.get("converged") is not False and self._fields.get("outcome") not in (
            "failed",
            "interrupted",
            "killed",
        )

    def to_dict(self) -> dict:
        """The fields as the command line prints them with --json (NaN as None, infinities as text)."""
        return json_safe(self._fields)

    def to_dataset(self, key: str | None = None):
        """A tabular field (a dict of equal-length lists, such as ``peclet_sweep``) as an xarray
        Dataset indexed by its first list; without ``key``, the file a sweep wrote."""
        import xarray as xr

        if key is None:
            if self._command != "sweep":
                raise ValueError(f"the {self._command} result: name its tabular field")
            with xr.open_dataset(self._fields["file"], engine="h5netcdf") as dataset:
                return dataset.load()
        table = self._fields[key]
        columns = {name: values for name, values in table.items() if isinstance(values, list)}
        index, *rest = columns
        return xr.Dataset(
            {name: (index, columns[name]) for name in rest if len(columns[name]) == len(columns[index])},
            coords={index: columns[index]},
            attrs={
                name: value
                for name, value in table.items()
                if not isinstance(value, (list, dict)) and value is not None
            },
        )
