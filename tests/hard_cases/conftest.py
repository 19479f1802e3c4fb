"""The hard-case table's summary: each case records its status, invariant, error and bound on its test
report (so the summary works under pytest-xdist too); the terminal summary prints them with the wall
time of each, and ``--hard-case-table PATH`` also writes the table as markdown (``make hardcases``)."""

import json
from pathlib import Path

import pytest

ROWS: list[dict] = []


def pytest_addoption(parser):
    parser.addoption("--hard-case-table", default=None, help="write the hard-case summary (markdown) here")


@pytest.fixture
def hard_case(request):
    """Call with the case's outcome: record(status=..., invariant=..., error=..., bound=...)."""

    def record(*, status: str, invariant: str, error: float, bound: float) -> None:
        request.node.user_properties.append(
            (
                "hard_case",
                json.dumps({"status": status, "invariant": invariant, "error": float(error), "bound": float(bound)}),
            )
        )

    return record


def pytest_runtest_logreport(report):
    if report.when != "call":
        return
    for key, value in report.user_properties:
        if key == "hard_case":
            ROWS.append(
                {
                    "case": _case_name(report.nodeid),
                    **json.loads(value),
                    "passed": report.passed,
                    "time_s": report.duration,
                }
            )


def _case_name(nodeid: str) -> str:
    """The parameter id of a parametrised case, else the test's name in words."""
    name = nodeid.split("::")[-1]
    if "[" in name:
        return name.split("[", 1)[1].rstrip("]")
    return name.removeprefix("test_").replace("_", " ")


def _table() -> list[str]:
    lines = ["| case | status | invariant | error | bound | passed | time (s) |", "|---|---|---|---:|---:|---|---:|"]
    for row in sorted(ROWS, key=lambda r: r["case"]):
        lines.append(
            f"| {row['case']} | {row['status']} | {row['invariant']} | {row['error']:.2e} | "
            f"{row['bound']:.0e} | {'yes' if row['passed'] else 'NO'} | {row['time_s']:.1f} |"
        )
    return lines


def pytest_terminal_summary(terminalreporter, config):
    if not ROWS:
        return
    terminalreporter.section("hard cases")
    for line in _table():
        terminalreporter.write_line(line)
    path = config.getoption("--hard-case-table", default=None)
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text("\n".join(_table()) + "\n")
