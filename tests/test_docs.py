"""The documents say what the code does: every command example of the README and the documentation runs
and prints what the page shows, the site builds without a warning, the README stays short, every link
stays inside the repository, and no document speaks of the work that made it (sessions, issue
numbers, commit hashes)."""

import contextlib
import io
import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from dynplate.cli import main

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").rglob("*.md"))]
SOURCES = [
    *sorted((ROOT / "dynplate").rglob("*.py")),
    *sorted((ROOT / "integrators").rglob("*.py")),
    *sorted((ROOT / "examples").rglob("*.py")),
    *sorted((ROOT / "examples").rglob("*.toml")),
    ROOT / "Makefile",
    ROOT / "pyproject.toml",
    ROOT / "mkdocs.yml",
]
CONSOLE = re.compile(r"```console\n(.*?)```", re.S)


def examples() -> list[tuple[str, str, str]]:
    """(page, command, what the page shows it prints) for every `$ dynplate ...` line of a console block."""
    found, seen = [], set()
    for page in PAGES:
        for block in CONSOLE.findall(page.read_text()):
            lines = block.strip().splitlines()
            for k, line in enumerate(lines):
                if line.startswith("$ dynplate ") and line not in seen:
                    seen.add(line)
                    shown = next((lines[j] for j in range(k + 1, len(lines)) if not lines[j].startswith("$")), "")
                    found.append((page.relative_to(ROOT).as_posix(), line[2:], shown))
    return found


def shown_fields(text: str) -> dict[str, str]:
    """The `"key": value` pairs a page shows (values as written, possibly cut with "...")."""
    return dict(re.findall(r'"(\w+)": ("[^"]*"|[^,}]+)', text))


def agrees(shown: str, value) -> bool:
    shown = shown.strip()
    if shown.startswith('"'):
        return value == shown.strip('"')
    if shown in ("true", "false", "null"):
        return value == json.loads(shown)
    if shown.endswith("..."):
        return repr(value).startswith(shown[:-3])
    return value == json.loads(shown)


@pytest.mark.parametrize("page, command, shown", examples(), ids=lambda x: x if len(x) < 60 else None)
def test_every_command_example_prints_what_its_page_shows(page, command, shown, tmp_path, monkeypatch):
    """Run in the repository (the scenes the pages name), each printed field equal to the page's, to
    the digits the page gives."""
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(shlex.split(command)[1:])
    assert status == 0, (page, command)
    printed = json.loads(out.getvalue())
    fields = shown_fields(shown)
    assert fields, (page, command, "the page shows no field")
    for key, value in fields.items():
        assert agrees(value, printed[key]), (page, command, key, value, printed[key])


def test_there_are_command_examples_on_the_readme_and_every_tutorial():
    pages = {page for page, _, _ in examples()}
    assert (
        "README.md" in pages and {f"docs/tutorials/{name}.md" for name in ("align", "flexible", "suspension")} <= pages
    )


def test_the_site_builds_without_a_warning(tmp_path):
    """`mkdocs build --strict` (a warning, a broken link or a missing snippet fails it)."""
    mkdocs = Path(sys.executable).parent / "mkdocs"
    if not mkdocs.exists():
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]')")
    done = subprocess.run(
        [str(mkdocs), "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**_environment(), "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "site" / "index.html").is_file() and (tmp_path / "site" / "api" / "index.html").is_file()


def _environment() -> dict:
    import os

    return dict(os.environ)


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250


LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_link_stays_inside_the_repository(page):
    """Relative links to files that exist (anchors allowed); none to a web address or outside the
    repository (a clone has nothing beside it)."""
    for target in LINK.findall(page.read_text()):
        path = target.split("#", 1)[0]
        if not path:
            continue
        assert "://" not in path and not path.startswith("/"), (page.name, target)
        resolved = (page.parent / path).resolve()
        assert resolved.is_relative_to(ROOT) and resolved.exists(), (page.name, target)


SESSION_WORDS = re.compile(r"\bsessions?\b|\bissue\s*#?\d+|\b(?:eighth|ninth|tenth|eleventh|twelfth) session", re.I)
COMMIT_HASH = re.compile(r"(?<![\w.-])(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}(?![\w.-])")


@pytest.mark.parametrize("path", PAGES + SOURCES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_documents_speak_of_the_project_alone(path):
    """No word of sessions, no issue numbers and no commit hashes: history goes to CHANGELOG.md by
    version."""
    text = path.read_text()
    assert not SESSION_WORDS.search(text), SESSION_WORDS.search(text).group(0)
    assert not COMMIT_HASH.search(text), COMMIT_HASH.search(text).group(0)


def test_every_tutorial_is_a_script_whose_figure_the_site_shows():
    for name in ("align", "phase_diagram", "flexible", "suspension", "infer"):
        script = ROOT / "examples" / f"tutorial_{name}.py"
        page = ROOT / "docs" / "tutorials" / f"{name.replace('_', '-')}.md"
        assert script.is_file() and f"examples/tutorial_{name}.py" in page.read_text()
        assert (ROOT / "docs" / "tutorials" / f"{name}.png").is_file()  # drawn by `make tutorials`
