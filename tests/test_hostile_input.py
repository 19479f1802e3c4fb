"""Hostile input (issue 10, item 2, second half): random scene TOML and random command lines get a named
error and exit status 2, never a traceback. Hypothesis with a fixed seed (derandomize) and bounded
examples here; counterexamples it found are kept as explicit examples."""

import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dynplate.cli import main
from dynplate.core.scene import Scene, load_scene
from dynplate.core.validation import ParameterError

BOUNDED = settings(
    max_examples=80,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

SECTIONS = {
    "platelet": ["shape", "aspect_ratio", "layers", "slip_length", "rigidity", "corner_radius_angstrom"],
    "run": ["phi0", "t_end", "max_revolutions", "steady_tolerance"],
    "numerics": [
        "tolerance",
        "resolution",
        "joint_levels",
        "nodes_per_panel",
        "rtol",
        "atol",
        "max_steps",
        "chunks",
        "quasi_static",
    ],
    "model": ["tension", "torque_density", "boundary", "equations"],
    "output": ["file"],
    "physical": [
        "length",
        "layers",
        "thickness",
        "slip_length",
        "viscosity",
        "shear_rate",
        "bending_rigidity",
        "temperature",
        "depth",
    ],
}
HOSTILE_STRINGS = [
    "nan",
    "inf",
    "-inf",
    "1e400",
    "2 um",
    "\u221e",
    "",
    " ",
    "graphene",
    "ellipse",
    "\x00",
    "\ud7ff\u00e9\u4e2d",
    "../../etc/passwd",
    "a" * 300,
    "8 Pa",
    "1 mPa s",
    "1e4 1/s",
    "25 degC",
    "2**100000 m",
    "1j m",
    "((",
    "-2 um",
    "nan nm",
    "0 nm",
]
values = st.one_of(
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(HOSTILE_STRINGS),
    st.text(max_size=12),
    st.lists(st.integers(min_value=-5, max_value=5), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
section_names = st.one_of(st.sampled_from(list(SECTIONS)), st.text(min_size=1, max_size=8))


@st.composite
def scene_tables(draw):
    """A nested dict like a parsed scene: known and unknown sections and keys, any values; a section
    may itself be a non-table value."""
    data = {}
    for name in draw(st.lists(section_names, max_size=5, unique=True)):
        if draw(st.integers(0, 9)) == 0:
            data[name] = draw(values)
            continue
        keys = st.one_of(st.sampled_from(SECTIONS.get(name, ["x"])), st.text(min_size=1, max_size=8))
        data[name] = draw(st.dictionaries(keys, values, max_size=6))
    return data


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def to_toml(data: dict) -> str:
    """TOML text of ``data`` (possibly invalid TOML for odd strings: load_scene must name that too)."""
    lines = [f"{json.dumps(name)} = {_toml_value(v)}" for name, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{json.dumps(name)}]")
            lines.extend(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def _load_or_named_error(path: Path) -> None:
    try:
        assert isinstance(load_scene(path), Scene)
    except ParameterError as error:
        assert str(error)


@BOUNDED
@given(scene_tables())
@example({"platelet": 5})  # a section that is not a table
@example({"platelet": {"shape": "graphene", "aspect_ratio": float("nan")}})
@example({"platelet": {"shape": "graphene", "aspect_ratio": 10, "slip_length": "inf"}})
@example({"platelet": {"shape": "graphene", "aspect_ratio": 1e308, "layers": 10**30}})
def test_random_scene_is_a_scene_or_a_named_error(tmp_path, data):
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    _load_or_named_error(path)


@BOUNDED
@given(st.binary(max_size=200))
@example(b"\xff\xfe\x00garbage")  # not UTF-8
@example(b"")  # empty: no [platelet]
def test_random_bytes_are_a_named_error(tmp_path, content):
    path = tmp_path / "scene.toml"
    path.write_bytes(content)
    _load_or_named_error(path)


def test_a_directory_or_missing_file_is_named(tmp_path):
    with pytest.raises(ParameterError, match="is a directory"):
        load_scene(tmp_path)
    with pytest.raises(ParameterError, match="does not exist"):
        load_scene(tmp_path / "nowhere.toml")


@BOUNDED
@given(
    scene_tables(),
    st.lists(
        st.tuples(
            st.sampled_from([f"{s}.{k}" for s, ks in SECTIONS.items() for k in ks] + ["platelet", "x.y", ".", "="]),
            st.sampled_from(HOSTILE_STRINGS + ["1", "-1", "0", "[1]", "{a=1}"]),
        ),
        max_size=3,
    ),
)
@example({"platelet": 5}, [("platelet.shape", "graphene")])  # --set into a section that is not a table
def test_simulate_command_with_a_random_scene_exits_2_or_would_run(tmp_path, capsys, monkeypatch, data, overrides):
    """The whole `dynplate simulate` front end (scene file, --set, output checks): exit 2 with
    "dynplate simulate: error: ..." on stderr, or a valid scene handed to the integrator (stubbed)."""
    handed = []
    monkeypatch.setattr("integrators.simulate", lambda scene, output, **kw: handed.append(scene) or _Stop())
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    argv = ["simulate", str(path), "-o", str(tmp_path / "out.h5")]
    for dotted, value in overrides:
        argv += ["--set", f"{dotted}={value}"]
    try:
        status = main(argv)
    except _Stop:
        status = None
    error = capsys.readouterr().err
    if handed:
        assert isinstance(handed[0], Scene)
    else:
        assert status == 2 and "dynplate simulate: error:" in error, error


class _Stop(Exception):
    """Raised by the stubbed integrator: the front end accepted the scene."""

    def __init__(self):
        super().__init__("stub")


FLAGS = {
    "omega": [
        "--shape",
        "--aspect-ratio",
        "--slip-length",
        "--layers",
        "--phi",
        "--resolution",
        "--joint-levels",
        "--tolerance",
    ],
    "critical-slip": [
        "--aspect-ratio",
        "--layers",
        "--resolution",
        "--joint-levels",
        "--tolerance",
        "--rigidity",
        "--method",
    ],
}
BAD_VALUES = ["nan", "-1", "1e400", "abc", "", "\u221e", "1e-400", "0x10"]
# values that are valid for some options: -1 for an angle; inf (1e400) for the rigidity and the slip
# length (rigid body, free slip); 0 (1e-400) where zero is allowed
VALID_FOR = {
    "--phi": {"-1", "1e-400"},
    "--rigidity": {"1e400"},
    "--slip-length": {"1e400", "1e-400"},
    "--joint-levels": {"1e-400"},
}


@BOUNDED
@given(st.sampled_from(sorted(FLAGS)), st.data())
def test_random_command_line_exits_2_with_a_named_error(capsys, monkeypatch, command, data):
    """A command line with at least one hostile value: exit 2 (argparse's or ours), the offending
    option named, no traceback, and nothing computed (the solvers are stubbed to fail the test)."""
    import dynplate.stokes.critical_slip as critical_slip
    import dynplate.stokes.rotation as rotation

    def must_not_run(*args, **kwargs):
        raise AssertionError("computation started with hostile input")

    monkeypatch.setattr(rotation, "rotation_rate", must_not_run)
    monkeypatch.setattr(critical_slip, "critical_slip_length", must_not_run)
    hostile = data.draw(st.sampled_from(FLAGS[command]))
    argv = [
        command,
        hostile,
        data.draw(st.sampled_from([v for v in BAD_VALUES if v not in VALID_FOR.get(hostile, ())])),
    ]
    if command == "omega" and hostile != "--shape":
        argv += ["--shape", "graphene"]
    if hostile != "--aspect-ratio":
        argv += ["--aspect-ratio", "10"]
    try:
        status = main(argv)
    except SystemExit as stop:  # argparse: unparsable value or unknown choice
        status = stop.code
    error = capsys.readouterr().err
    assert status == 2, (argv, error)
    assert "error" in error and "Traceback" not in error
    assert hostile.lstrip("-").replace("-", "_") in error.replace("-", "_") or hostile in error, (argv, error)


@BOUNDED
@given(
    st.sampled_from(["brownian", "rheology"]),
    scene_tables(),
    st.lists(st.sampled_from(["--peclet", "--peclet-sweep", "--slip-sweep", "-o"]), max_size=2),
    st.lists(st.sampled_from(HOSTILE_STRINGS + ["1", "-1", "0", "1e20", "out.png", "out.txt"]), min_size=3, max_size=3),
)
@example(
    "brownian",
    {"platelet": {"shape": "graphene", "aspect_ratio": 10, "slip_length": 8.0}, "run": {"t_end": 1.0}},
    ["--peclet-sweep"],
    ["1", "10", "3"],
)  # sweep without -o
@example(
    "rheology",
    {"platelet": {"shape": "graphene", "aspect_ratio": 10, "slip_length": 8.0}, "run": {"t_end": 1.0, "peclet": -3.0}},
    [],
    ["1", "1", "1"],
)  # run.peclet out of range
def test_suspension_commands_with_random_input_exit_2_or_would_run(
    tmp_path, capsys, monkeypatch, command, data, options, arguments
):
    """`dynplate brownian` / `rheology` with a random scene and random options: exit 2 with
    "dynplate COMMAND: error: ..." before any work, or a valid scene handed to the drift (stubbed)."""
    handed = []
    monkeypatch.setattr(
        "dynplate.suspension.scene_drift.scene_drift", lambda scene: handed.append(scene) or _raise_stop()
    )
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    argv = [command, str(path)]
    for option in options:
        argv += [option, *(arguments if option.endswith("sweep") else arguments[:1])]
    try:
        status = main(argv)
    except _Stop:
        status = None
    except SystemExit as stop:  # argparse: an unparsable value
        status = stop.code
    error = capsys.readouterr().err
    if handed:
        assert isinstance(handed[0], Scene)
    else:
        assert status == 2 and "Traceback" not in error and "error" in error, (argv, error)


def _raise_stop():
    raise _Stop()


@BOUNDED
@given(
    scene_tables(),
    st.dictionaries(
        st.sampled_from(
            ["platelet.slip_length", "platelet.aspect_ratio", "platelet.slip_over_b", "run.phi0", "x", "a.b"]
        ),
        st.one_of(
            values,
            st.lists(values, max_size=3),
            st.dictionaries(st.sampled_from(["geomspace", "linspace", "x"]), st.lists(values, max_size=4), max_size=2),
        ),
        max_size=3,
    ),
    st.sampled_from(["omega", "critical-slip", "simulate", "nothing", ""]),
)
def test_sweep_command_with_a_random_sweep_file_exits_2_or_would_run(tmp_path, capsys, monkeypatch, base, axes, task):
    """`dynplate sweep` on a random sweep file: exit 2 with a named error before any work, or a valid
    sweep handed to the runner (stubbed)."""
    handed = []
    monkeypatch.setattr(
        "dynplate.sweeps.runner.run_sweep", lambda sweep, out, **kw: handed.append(sweep) or _raise_stop()
    )
    path = tmp_path / "sweep.toml"
    lines = [f'task = "{task}"']
    for name, table in base.items():
        if isinstance(table, dict):
            lines.append(f"[base.{json.dumps(name)}]")
            lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in table.items()]
    lines.append("[axes]")
    lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in axes.items()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        status = main(["sweep", str(path), "-o", str(tmp_path / "out.nc"), "--workers", "0"])
    except _Stop:
        status = None
    error = capsys.readouterr().err
    if not handed:
        assert status == 2 and "dynplate sweep: error:" in error and "Traceback" not in error, error


@BOUNDED
@given(
    st.sampled_from(["analyze", "plot", "plot-sweep"]),
    st.one_of(st.binary(max_size=64), st.sampled_from([b"\x89HDF\r\n\x1a\n" + bytes(8), b"CDF\x01", b""])),
    st.sampled_from(["out.png", "out.txt", "out", "out.PDF"]),
)
def test_file_commands_on_random_files_exit_2(tmp_path, capsys, command, content, figure):
    """`analyze`, `plot` and `plot-sweep` on a file of random bytes (or an empty or truncated HDF5 /
    NetCDF header): exit 2 with a named error, never a traceback."""
    path = tmp_path / "input.h5"
    path.write_bytes(content)
    argv = [command, str(path)] + (["-o", str(tmp_path / figure)] if command != "analyze" else ["--json"])
    status = main(argv)
    error = capsys.readouterr().err
    assert status == 2 and f"dynplate {command}: error:" in error and "Traceback" not in error, error
