"""Runs the Python snippets of Markdown files as written: every ```python block, each in its own
namespace, in a scratch working directory (so relative outputs such as ``skill.json`` land there).

    python tests/snippets.py README.md docs/skill-file.md ...

Exits 1 naming the file, the block's first line number and the error when a block fails. Used by
``make test`` twice: in the development venv for every document (``tests/python/test_doc_snippets.py``)
and in a fresh venv outside the repository with only the built wheel installed, for the README."""

from __future__ import annotations

import os
import pathlib
import re
import sys
import tempfile
import traceback

BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def blocks(path: pathlib.Path) -> list[tuple[int, str]]:
    """(1-based line of the block's first code line, code) for every python block."""
    text = path.read_text()
    return [(text[: m.start(1)].count("\n") + 1, m.group(1)) for m in BLOCK.finditer(text)]


def run(paths: list[pathlib.Path]) -> list[str]:
    """Runs every block; returns one message per failing block."""
    failures = []
    here = os.getcwd()
    for path in paths:
        for line, code in blocks(path):
            with tempfile.TemporaryDirectory() as scratch:
                os.chdir(scratch)
                try:
                    exec(compile(code, f"{path}:{line}", "exec"), {"__name__": "__snippet__"})
                except Exception:
                    failures.append(f"{path}:{line}: {traceback.format_exc(limit=-1).strip()}")
                finally:
                    os.chdir(here)
    return failures


def main(argv: list[str]) -> int:
    paths = [pathlib.Path(a).resolve() for a in argv]
    n = sum(len(blocks(p)) for p in paths)
    failures = run(paths)
    for f in failures:
        print(f, file=sys.stderr)
    print(f"snippets: {n - len(failures)}/{n} python blocks of {len(paths)} files ran")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
