"""Sphinx configuration of mmagents' site (``make docs`` builds it into docs/_build/html/).

Sphinx rather than MkDocs: the docstrings cross-reference in Sphinx's roles
(:class:`World`, :meth:`Robot.cached`), which autodoc and napoleon render as links and MkDocs'
mkdocstrings would print as text; myst-nb executes the notebooks at each build and fails it
on a failing cell; ``-W`` makes every warning (a broken reference, an unknown page) an error.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from importlib.metadata import version as _version  # noqa: E402

project = "mmagents"
author = "the mmagents developers"
release = version = _version("mmagents")
extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "sphinx-mathjax-offline",  # MathJax from the package, not a CDN: the site reads offline
]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
# Options in prose stay as typed: no "--runtime" turned into an en dash.
smartquotes = False
html_title = "mmagents"
html_static_path: list[str] = []
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# The notebooks run at every build, in the notebooks' folder; a failing cell fails the build.
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 900
nb_execution_show_tb = True

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True  # "Attributes:" as fields: autodoc documents the attributes themselves

# A reference to nothing fails the build (with -W): a docstring's :class:, :func:, :mod:...
# and every type a signature names must be a documented object. There is no intersphinx:
# the build runs offline, and neither numpy, Pinocchio, coal nor Python's own documentation
# ships its objects.inv with the package (intersphinx would fetch them over the network).
nitpicky = True
# So the names other projects document, and only those, are let through unlinked (their
# text still shows). Never an mmagents name: a reference to one of ours must resolve.
nitpick_ignore = [
    # numpy's array types, as the signatures write them (numpy.typing imported for the
    # type checker only, so autodoc sees the names as written).
    ("py:class", "ArrayLike"),
    ("py:class", "NDArray"),
    ("py:class", "np.float64"),
    ("py:class", "numpy.ndarray"),
    ("py:class", "numpy.dtype"),
    ("py:class", "numpy.float64"),
    # Pinocchio's model, data and placements; coal's collision geometry.
    ("py:class", "pin.Model"),
    ("py:class", "pin.Data"),
    ("py:class", "pinocchio.pinocchio_pywrap_default.SE3"),
    ("py:class", "coal.CollisionGeometry"),
    # Python's standard library, as the signatures name it.
    ("py:class", "Path"),
    ("py:class", "pathlib.Path"),
    ("py:class", "os.PathLike"),
    ("py:class", "collections.Counter"),
    ("py:class", "enum.StrEnum"),
    ("py:func", "time.perf_counter"),
]
nitpick_ignore_regex = [
    # Python's abstract containers (Mapping, Sequence, Iterable, Callable...), every one.
    ("py:class", r"collections\.abc\.[A-Z]\w*"),
]


def _keep_first_line(app, what, name, obj, options, lines):
    """Give back the words napoleon took from a constant's or property's first line as a type.

    Napoleon reads "Words: more" on the first line of a ``#:`` comment or a property's
    docstring as "type: description" and links the words as a class ("The paper's Table 2"
    a reference to nothing). mmagents writes no type in a docstring (autodoc takes them from
    the annotations), so the line is put back as written.
    """
    if what in ("attribute", "data", "property") and len(lines) >= 2:
        if lines[-1].startswith(":type: ") and lines[-2] == "":
            words = lines.pop()[len(":type: ") :]
            lines.pop()
            first = next((i for i, line in enumerate(lines) if line.strip()), None)
            if first is None:
                lines.append(words)
            else:
                lines[first] = f"{words}: {lines[first]}"


def setup(app):
    """Sphinx's hook for this project: the handler above, after napoleon's (priority 500)."""
    app.connect("autodoc-process-docstring", _keep_first_line, priority=600)
