"""Sphinx configuration of the documentation site (``make api``: HTML into build/api/).

The guide pages (guide/) and the committed outputs (outputs/) are Markdown, read by MyST; the API
reference is reStructuredText with autodoc.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sphinx.application import Sphinx

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

import pumptrack  # noqa: E402

project = "pumptrack"
author = "The pumptrack developers"
release = version = pumptrack.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.viewcode", "myst_parser"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
# Anchors for the Markdown headings, so that page.md#a-heading links resolve.
myst_heading_anchors = 3
# Signatures as written (PEP 563 strings stay readable: NDArray[np.float64], Params | None).
autodoc_typehints = "signature"
autodoc_member_order = "bysource"
# Keep the array aliases' names in signatures instead of expanding NDArray's generics.
autodoc_type_aliases = {
    "FloatArray": "pumptrack.arrays.FloatArray",
    "BoolArray": "pumptrack.arrays.BoolArray",
    "ArrayLike": "numpy.typing.ArrayLike",
}
autodoc_default_options = {"members": True, "show-inheritance": True}
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_static_path: list[str] = []

#: A link to a file beside an included Markdown file, ``[states.png](states.png)`` (not an image).
_LOCAL_LINK = re.compile(r"(?<!!)\[([^\]]*)\]\((?![a-z][a-z0-9+.-]*:|[#/])([^)\s]+)\)")


def _links_beside_the_included_file(
    app: Sphinx, relative_path: Path, parent_docname: str, content: list[str]
) -> None:
    """Point links in an included file (outputs/ includes the committed reports) at the files.

    MyST resolves a link in included text from the including page; the committed reports link the
    figures beside them, so each such link is rewritten relative to the source folder (``/...``).
    """
    folder = (Path(app.srcdir) / relative_path).parent

    def absolute(match: re.Match[str]) -> str:
        target = folder / match.group(2)
        if not target.exists():
            return match.group(0)
        return f"[{match.group(1)}](/{Path(os.path.relpath(target, app.srcdir)).as_posix()})"

    content[0] = _LOCAL_LINK.sub(absolute, content[0])


def setup(app: Sphinx) -> None:
    """Sphinx's hook for the configuration's own extension code."""
    app.connect("include-read", _links_beside_the_included_file)
