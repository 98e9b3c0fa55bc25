"""Sphinx configuration of the tracked-env documentation site.

Build: ``npm ci --prefix docs`` (MathJax, once), then
``sphinx-build -W -b html docs docs/_build/html`` (the ``docs`` extra). No network is used,
neither by the build nor by the pages: no intersphinx, no remote images, and MathJax served
from the site's own ``_static/mathjax``.
"""

import shutil
import sys
from pathlib import Path

from sphinx.errors import ConfigError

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
exclude_patterns = ["_build", "_scripts", "_ext", "node_modules", "**/*.csv", "**/_*.md"]

html_theme = "furo"
html_title = f"tracked-env {release}"
html_static_path = ["_static"]
html_css_files = ["tables.css"]  # docs/_static/tables.css

# MathJax 3 from the npm package of docs/package.json (npm ci --prefix docs), copied into the
# site: its TeX-to-HTML bundle, the fonts it loads and the TeX extensions it may autoload
MATHJAX = Path(__file__).parent / "node_modules" / "mathjax" / "es5"
MATHJAX_FILES = ["tex-chtml.js", "output/chtml/fonts/woff-v2", "input/tex/extensions"]
mathjax_path = "mathjax/tex-chtml.js"

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# a method without a docstring of its own (reset, step, render) shows none, not Gymnasium's
autodoc_inherit_docstrings = False


def _check_mathjax(app):
    if app.builder.format == "html" and not (MATHJAX / MATHJAX_FILES[0]).is_file():
        raise ConfigError(f"MathJax is not installed in {MATHJAX.parent}: run npm ci --prefix docs")


def _copy_mathjax(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    for name in MATHJAX_FILES:
        source, target = MATHJAX / name, Path(app.outdir) / "_static" / "mathjax" / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, target, dirs_exist_ok=True)
        else:
            shutil.copy2(source, target)


def setup(app):
    app.connect("builder-inited", _check_mathjax)
    app.connect("build-finished", _copy_mathjax)
