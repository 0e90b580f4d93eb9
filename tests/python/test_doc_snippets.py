"""Every Python snippet of the README and the docs runs as written (tests/snippets.py)."""

import pathlib
import shlex
import subprocess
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


BIN = {"pbd-ctrl": "pbd-ctrl", "pbd-learn": "pbd-learn", "pbd-rt-ctrl": "pbd-ctrl"}


def shell_lines(path):
    """(line number, line) of every line inside a non-Python fenced block."""
    inside, lang = False, ""
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if line.startswith("```"):
            inside, lang = (not inside), line[3:].strip()
            continue
        if inside and lang != "python":
            yield n, line


def documented_commands():
    """Every `pbd-ctrl ...` / `pbd-learn ...` command line of the docs' shell blocks (also as
    `target/release/...` or `cargo run --release -p ... --`), as (file:line, binary, args)."""
    out = []
    for path in DOCS:
        for n, line in shell_lines(path):
            line = line.split(" #")[0].strip().rstrip("&").strip()
            if not line.startswith(("target/release/pbd-", "pbd-ctrl ", "pbd-learn ", "cargo run")):
                continue
            words = shlex.split(line)
            if words[:3] == ["cargo", "run", "--release"] and "--" in words:
                exe, args = BIN.get(words[words.index("-p") + 1]), words[words.index("--") + 1:]
            elif pathlib.Path(words[0]).name in ("pbd-ctrl", "pbd-learn"):
                exe, args = pathlib.Path(words[0]).name, words[1:]
            else:
                continue
            if not args or not args[0].replace("-", "").isalpha():
                continue  # prose or a diagram that names the binary, not a command
            end = next((k for k, a in enumerate(args) if a in (">", ">>", "|", "&&")), len(args))
            out.append((f"{path.relative_to(ROOT)}:{n}", exe, args[:end]))
    return out


def test_every_documented_command_line_parses():
    """Each documented command parses as written: its subcommand and options exist (checked
    with `--help` appended, so nothing runs)."""
    cmds = documented_commands()
    assert len(cmds) >= 10
    target = ROOT / "target" / "release"
    for where, exe, args in cmds:
        p = subprocess.run([str(target / exe), *args, "--help"], capture_output=True, text=True, timeout=30)
        assert p.returncode == 0, f"{where}: {exe} {' '.join(args)}: {p.stderr.strip()}"
