"""Sphinx configuration of the tracked-env documentation site.

Build: ``sphinx-build -W -b html docs docs/_build/html`` (the ``docs`` extra). No network
is used: no intersphinx, no remote images.
"""

import sys
from pathlib import Path

import tracked_env

# docs/_ext: plain_docstrings (the docstrings as plain text) and cli_reference (the full
# parser of the CLI reference page)
sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "tracked-env"
author = "tracked-env developers"
copyright = "tracked-env developers, MIT licence"
release = version = tracked_env.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # the docstrings' Args: and Attributes: sections
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "plain_docstrings",
]

# MyST: $...$ and $$...$$ math (with amsmath environments), ::: fences, heading anchors
# for links such as [Speed](#speed)
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

source_suffix = {".md": "markdown"}
# _*.md: parts included into pages, not pages
exclude_patterns = ["_build", "_scripts", "_ext", "**/*.csv", "**/_*.md"]

html_theme = "furo"
html_title = f"tracked-env {release}"
html_static_path = ["_static"]

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# a method without a docstring of its own (reset, step, render) shows none, not Gymnasium's
autodoc_inherit_docstrings = False
