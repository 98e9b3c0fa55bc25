"""A Sphinx extension: the project's docstrings read as the plain text they are written in.

The docstrings use reST's ``literals``, *emphasis* and :role:`references`, but otherwise
plain text: ``|x|`` is an absolute value (reST would take it for a substitution),
``*_deg`` a pattern of key names (reST: an emphasis left open), and an indented block
after a blank line is a code example (reST: a block quote or a definition list).
``plain`` escapes the first two outside literals and ``literal_blocks`` makes the third a
literal block, so the docstrings stay as they are written.
"""

import re

_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")  # spans left alone
_MARKUP = re.compile(r"\||\*(?=[_-])")  # a pipe; a star before _ or - (a name pattern)


def plain(text: str) -> str:
    """``text`` with its pipes and name-pattern stars escaped outside literal spans."""
    parts = _LITERAL.split(text)
    return "".join(p if i % 2 else _MARKUP.sub(r"\\\g<0>", p) for i, p in enumerate(parts))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def literal_blocks(lines: list[str]) -> list[str]:
    """``lines`` with a ``::`` paragraph before each code block that lacks one: a block
    after a blank line, 4 or more columns deeper than the text before it."""
    out: list[str] = []
    text_indent, code_indent = 0, None  # code_indent: None outside a literal block
    for i, line in enumerate(lines):
        if not line.strip():
            out.append(line)
            continue
        if code_indent is not None and _indent(line) >= code_indent:
            out.append(line)
            continue
        code_indent = None
        if i > 0 and not lines[i - 1].strip() and _indent(line) >= text_indent + 4:
            out.extend(["::", ""])
            code_indent = _indent(line)
        else:
            text_indent = _indent(line)
            if line.rstrip().endswith("::"):
                code_indent = text_indent + 1
        out.append(line)
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = literal_blocks([plain(line) for line in lines])


def setup(app):
    # before napoleon (priority 500), which turns the Args: sections into reST
    app.connect("autodoc-process-docstring", _process, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
