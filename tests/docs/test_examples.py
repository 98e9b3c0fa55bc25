"""The examples of README.md and of the documentation site run, and the commands parse.

The pages are README.md and every Markdown page the site builds (docs/**/*.md less the
``exclude_patterns`` of docs/conf.py); a part that pages include (``docs/**/_*.md``, through
a ```{include} block) is read where its first including page includes it, so its blocks
run and are checked once. Code blocks are found by markdown-it-py, the parser MyST renders
the site with: fenced blocks and indented (4-space) ones.

The ```python blocks of a page run in order in one namespace (as a reader types them in
one session) in a temporary working folder, but for those that the comment right before
them marks ``<!-- not-runnable: reason -->`` (never run) or ``<!-- slow: reason -->`` (run
in the page's second run, with ``-m slow``). Every command of a ```bash, ```console, ```sh
or ```shell block or of an indented code block (continuation lines ending in a backslash
joined) that runs ``tracked-env`` (also after ``&&``, or as ``.venv/bin/tracked-env``) is
parsed by the CLI's parser, and every one that runs ``python benchmarks/<script>.py`` by
that script's own parser (its ``build_parser()``), without running them
(docs/contributing.md). README.md's two commands are the ones ``.ci/run`` reads and the
getting-started page shows.
"""

from __future__ import annotations

import ast
import contextlib
import functools
import importlib.util
import io
import re
import shlex
import subprocess
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

from tracked_env.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
BENCHMARKS = ROOT / "benchmarks"


def _exclude_patterns() -> list[str]:
    """docs/conf.py's ``exclude_patterns``, read without importing Sphinx."""
    tree = ast.parse((DOCS / "conf.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "exclude_patterns" for t in node.targets
        ):
            return ast.literal_eval(node.value)
    raise AssertionError("docs/conf.py sets no exclude_patterns")


def _pattern(glob: str) -> re.Pattern:
    """A glob as Sphinx matches it: ``*`` stops at a slash, ``**`` does not."""
    parts = re.split(r"(\*\*|\*|\?)", glob)
    wild = {"**": ".*", "*": "[^/]*", "?": "[^/]"}
    return re.compile("".join(wild.get(p, re.escape(p)) for p in parts) + "$")


def _excluded(relative: str, patterns: list[str]) -> bool:
    """Sphinx's rule: a pattern excludes a path or any folder above it; ``**/x`` matches
    ``x`` at the top too."""
    globs = patterns + [p[3:] for p in patterns if p.startswith("**/")]
    matchers = [_pattern(g) for g in globs]
    parts = relative.split("/")
    prefixes = ["/".join(parts[: k + 1]) for k in range(len(parts))]
    return any(m.match(prefix) for m in matchers for prefix in prefixes)


def _site_pages() -> list[Path]:
    patterns = _exclude_patterns()
    return [
        path
        for path in sorted(DOCS.rglob("*.md"))
        if not _excluded(path.relative_to(DOCS).as_posix(), patterns)
    ]


SITE_PAGES = _site_pages()
PAGES = [ROOT / "README.md", *SITE_PAGES]

_MD = MarkdownIt("commonmark")
_MARK = re.compile(r"<!--\s*(?P<kind>not-runnable|slow):\s*(?P<reason>.+?)\s*-->\s*$")
# ```{code-block} python and ```{code} python are MyST's directive forms of ```python
_CODE_DIRECTIVES = ("{code-block}", "{code}", "{sourcecode}")


class Block:
    """A code block as the site renders it: its file, the line of its fence (of its first
    line if indented), the line of its first content line, its language ("" for an indented
    block), its text, and the mark right before it."""

    def __init__(self, path: Path, line: int, first: int, lang: str, body: str, before: str):
        self.path, self.line, self.first, self.lang, self.body = path, line, first, lang, body
        mark = _MARK.search(before)
        self.mark = mark and mark.group("kind")
        self.reason = mark and mark.group("reason")

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def _read_blocks(path: Path, included: set[Path]) -> list[Block]:
    """The code blocks of one file in order, those of a part it includes in place (a part
    only at its first inclusion: ``included`` holds those already read)."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    blocks = []
    for token in _MD.parse(text):
        if token.type not in ("fence", "code_block") or token.map is None:
            continue
        start = token.map[0]  # 0-based line of the fence (or of an indented block's 1st line)
        words = token.info.split()
        if words and words[0] == "{include}":
            part = (path.parent / words[1]).resolve()
            assert not token.content.strip(), (
                f"{path.relative_to(ROOT)}:{start + 1}: the include's options are not read "
                "by tests/docs/test_examples.py"
            )
            if part not in included:
                included.add(part)
                blocks += _read_blocks(part, included)
            continue
        lang = words[1] if len(words) > 1 and words[0] in _CODE_DIRECTIVES else (words or [""])[0]
        if token.type == "code_block":
            lang = ""
        before = next((row for row in reversed(lines[:start]) if row.strip()), "")
        first = start + 2 if token.type == "fence" else start + 1
        blocks.append(Block(path, start + 1, first, lang, token.content, before))
    return blocks


def _all_blocks() -> dict[Path, list[Block]]:
    included: set[Path] = set()
    return {page: _read_blocks(page, included) for page in PAGES}


BLOCKS = _all_blocks()


def _id(page: Path) -> str:
    return str(page.relative_to(ROOT))


def test_every_part_is_included_by_a_page():
    """A part (docs/**/_*.md) reaches the site, and these tests, only through a page."""
    parts = {p.resolve() for p in DOCS.rglob("_*.md") if "node_modules" not in p.parts}
    parts -= {p.resolve() for p in SITE_PAGES}
    read = {b.path.resolve() for blocks in BLOCKS.values() for b in blocks}
    text = "\n".join(page.read_text(encoding="utf-8") for page in SITE_PAGES)
    for part in sorted(parts):
        assert "{include} " + part.name in text, f"{part.relative_to(ROOT)} is included by no page"
        if "```" in part.read_text(encoding="utf-8"):
            assert part in read, f"{part.relative_to(ROOT)}'s blocks are not read"


def _pages_params():
    """One run per page of its python blocks; a page with slow blocks has a second, slow run
    with them."""
    for page, blocks in BLOCKS.items():
        python = [b for b in blocks if b.lang == "python"]
        if not python:
            continue
        yield pytest.param(python, False, id=_id(page))
        if any(b.mark == "slow" for b in python):
            yield pytest.param(python, True, id=f"{_id(page)}:slow", marks=pytest.mark.slow)


@pytest.mark.parametrize("blocks, with_slow", list(_pages_params()))
def test_python_blocks_run(blocks, with_slow, tmp_path, monkeypatch):
    """A page's blocks run in order in one namespace, as a reader types them in one session."""
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__example__"}
    for block in blocks:
        if block.mark == "not-runnable" or (block.mark == "slow" and not with_slow):
            continue
        exec(compile(block.body, block.id, "exec"), namespace)


def _logical_lines(body: str, first: int):
    """(line number, text) of a shell block's lines, a line ending in a backslash joined
    with the next (the number is the first one's)."""
    row, start = "", None
    for k, line in enumerate(body.splitlines()):
        if start is None:
            start = first + k
        if line.rstrip().endswith("\\"):
            row += line.rstrip()[:-1] + " "
            continue
        yield start, row + line
        row, start = "", None
    if start is not None:
        yield start, row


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


_SCRIPT = re.compile(r"^(\./)?benchmarks/[\w.-]+\.py$")


def _program(words: list[str]) -> tuple[str, list[str]] | None:
    """("tracked-env" or a benchmark script's path, its arguments) of a command, or None."""
    while words and re.match(r"^\w+=", words[0]):  # VAR=value before the command
        words = words[1:]
    if not words:
        return None
    if Path(words[0]).name == "tracked-env":
        return "tracked-env", words[1:]
    if re.fullmatch(r"python(3(\.\d+)?)?", Path(words[0]).name) and len(words) > 1:
        if _SCRIPT.match(words[1]):
            return words[1].removeprefix("./"), words[2:]
    return None


def _commands():
    """(program, argv) of every tracked-env and benchmark command shown in a shell block or
    an indented code block, its id the page, the line and the command."""
    for blocks in BLOCKS.values():
        for block in blocks:
            if block.lang not in ("", "bash", "console", "sh", "shell"):
                continue
            if block.mark == "not-runnable":
                continue
            for line, row in _logical_lines(block.body, block.first):
                where = f"{block.path.relative_to(ROOT)}:{line}"
                try:
                    commands = _commands_of(row.strip().removeprefix("$ "))
                except ValueError:  # unbalanced quotes: output, or a command to mend
                    if "tracked-env" in row or "benchmarks/" in row:
                        yield pytest.param("shell", [row], id=f"{where}:shell")
                    continue
                for words in commands:
                    found = _program(words)
                    if found is None:
                        continue
                    program, argv = found
                    name = argv[0] if program == "tracked-env" and argv else Path(program).name
                    yield pytest.param(program, argv, id=f"{where}:{name}")


COMMANDS = list(_commands())


def test_commands_are_found():
    programs = [p.values[0] for p in COMMANDS if p.values[0] != "shell"]
    assert programs.count("tracked-env") >= 60
    assert len(programs) - programs.count("tracked-env") >= 3  # python benchmarks/...py


@functools.cache
def _script_parser(script: str):
    path = ROOT / script
    assert path.is_file(), f"{script} is not in the repository"
    spec = importlib.util.spec_from_file_location(f"_benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert hasattr(module, "build_parser"), f"{script} has no build_parser()"
    parser = module.build_parser()
    parser.prog = path.name  # its errors name the script, as when run
    return parser


@pytest.mark.parametrize("program, argv", COMMANDS)
def test_command_parses(program, argv):
    if program == "shell":
        pytest.fail(f"{argv[0]}: not a shell line (unbalanced quotes)")
    if program == "tracked-env":
        command = next((a for a in argv if not a.startswith("-")), None)
        parser = build_parser(command)
    else:
        parser = _script_parser(program)
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            parser.parse_args(argv)
    except SystemExit as exc:
        error = stderr.getvalue().strip().splitlines()[-1:] or [f"exit {exc.code}"]
        pytest.fail(f"{program} {shlex.join(argv)}: the parser refused it: {error[0]}")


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
