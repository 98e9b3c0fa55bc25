"""The examples of README.md and of the documentation site run, and the commands parse.

The ```python blocks of a page run in order in one namespace (as a reader types them in
one session) in a temporary working folder, but for those that the comment right before
them marks ``<!-- not-runnable: reason -->`` (never run) or ``<!-- slow: reason -->`` (run
in the page's second run, with ``-m slow``). Every line of a
```bash or ```console block that runs ``tracked-env`` (also after ``&&``, or as
``.venv/bin/tracked-env``) is parsed by the CLI's parser, without running it
(docs/contributing.md). README.md's two commands are the ones ``.ci/run`` reads and the
getting-started page shows.
"""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import pytest

from tracked_env.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
# README.md and the site's pages written as pages (not the reference notes they include)
PAGES = [
    ROOT / "README.md",
    DOCS / "index.md",
    DOCS / "getting_started.md",
    DOCS / "design_tools.md",
    DOCS / "agents.md",
    DOCS / "contributing.md",
    DOCS / "changelog.md",
    *sorted((DOCS / "environments").glob("*.md")),
]

_FENCE = re.compile(
    r"^(?P<indent> *)```+[ \t]*\{?(?P<lang>[\w-]*)\}?[^\n]*\n(?P<body>.*?)"
    r"^(?P=indent)```+[ \t]*$",
    re.M | re.S,
)
_MARK = re.compile(r"<!--\s*(?P<kind>not-runnable|slow):\s*(?P<reason>.+?)\s*-->\s*$")


def _blocks(lang: tuple[str, ...]):
    """(page, line, body, mark, reason) of every fenced block of one of the languages."""
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in _FENCE.finditer(text):
            if m.group("lang") not in lang:
                continue
            before = text[: m.start()].rstrip().rsplit("\n", 1)[-1]
            mark = _MARK.search(before)
            line = text.count("\n", 0, m.start()) + 1
            yield (page, line, m.group("body"), mark and mark.group("kind"), mark and mark.group("reason"))


def _id(page: Path, line: int) -> str:
    return f"{page.relative_to(ROOT)}:{line}"


def _pages_params():
    """One run per page of its python blocks; a page with slow blocks has a second, slow run
    with them."""
    for page in PAGES:
        blocks = [b for b in _blocks(("python",)) if b[0] == page]
        if not blocks:
            continue
        yield pytest.param(page, blocks, False, id=str(page.relative_to(ROOT)))
        if any(b[3] == "slow" for b in blocks):
            yield pytest.param(
                page, blocks, True, id=f"{page.relative_to(ROOT)}:slow", marks=pytest.mark.slow
            )


@pytest.mark.parametrize("page, blocks, with_slow", list(_pages_params()))
def test_python_blocks_run(page, blocks, with_slow, tmp_path, monkeypatch):
    """A page's blocks run in order in one namespace, as a reader types them in one session."""
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__example__"}
    for _page, line, body, mark, _reason in blocks:
        if mark == "not-runnable" or (mark == "slow" and not with_slow):
            continue
        exec(compile(body, f"{_id(page, line)}", "exec"), namespace)


def _commands():
    """(id, argv) of every tracked-env command shown in a shell block."""
    for page, line, body, mark, _reason in _blocks(("bash", "console", "sh", "shell")):
        if mark == "not-runnable":
            continue
        for k, row in enumerate(body.replace("\\\n", " ").splitlines()):  # continuations joined
            for words in _commands_of(row.strip().removeprefix("$ ")):
                if words and Path(words[0]).name == "tracked-env":
                    yield pytest.param(words[1:], id=f"{_id(page, line + 1 + k)}:{words[1]}")


def _commands_of(row: str) -> list[list[str]]:
    """The words of each command of a shell line (``a && b``; a quoted ``&&`` stays a word)."""
    lexer = shlex.shlex(row, posix=True, punctuation_chars="&|;")
    lexer.whitespace_split, lexer.commenters = True, "#"
    commands = [[]]
    for token in lexer:
        if token in ("&&", "||", ";", "|"):
            commands.append([])
        else:
            commands[-1].append(token)
    return commands


COMMANDS = list(_commands())


def test_commands_are_found():
    assert len(COMMANDS) >= 20


@pytest.mark.parametrize("argv", COMMANDS)
def test_command_parses(argv):
    command = next((a for a in argv if not a.startswith("-")), None)
    try:
        build_parser(command).parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"tracked-env {shlex.join(argv)}: the parser refused it (exit {exc.code})")


@pytest.mark.parametrize("marker", ["main-command", "test-command"])
def test_readme_commands_are_the_ones_ci_runs_and_getting_started_shows(marker):
    """The command after README.md's marker, read as .ci/run reads the test command (its own
    awk line, the marker swapped), installs torch first and is shown on the getting-started
    page as it is."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    awk = next(line for line in ci.splitlines() if line.startswith("cmd=$(awk "))
    script = awk.removeprefix("cmd=$(").removesuffix(")").replace("test-command", marker)
    command = subprocess.run(
        ["bash", "-c", script], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert command.startswith("python3 -m venv ")
    assert command.split(" && ")[1].endswith("/bin/pip install -q torch==2.13.0")
    page = (DOCS / "getting_started.md").read_text(encoding="utf-8")
    assert command in page.splitlines()
