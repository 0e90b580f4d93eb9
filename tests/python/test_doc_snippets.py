"""Every Python snippet of the README and the docs runs as written (tests/snippets.py)."""

import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

import snippets  # noqa: E402

DOCS = [ROOT / "README.md", ROOT / "sim" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_there_are_snippets_to_run():
    assert sum(len(snippets.blocks(p)) for p in DOCS) >= 4


def test_every_python_snippet_runs():
    failures = snippets.run(DOCS)
    assert not failures, "\n\n".join(failures)
