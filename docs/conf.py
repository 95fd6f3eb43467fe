"""Sphinx configuration of the higsym documentation site.

Build it with ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (README.md); CI
builds it with warnings as errors. The API reference is autodoc + numpydoc over each module's
``__all__``; the notebooks (jupytext percent scripts in ``notebooks/``, linked here as
``docs/notebooks``) are executed by myst-nb during the build, and an error in any cell fails it.
"""

from __future__ import annotations

import os

import higsym

project = "higsym"
author = "higsym developers"
copyright = "2026, higsym developers"
release = higsym.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
]

# the notebooks are jupytext percent scripts: myst-nb reads them through jupytext
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
exclude_patterns = ["_build", "conf.py", "gallery", "notebooks/README*"]
nb_execution_mode = os.environ.get("HIGSYM_DOCS_EXECUTE", "force")
nb_execution_raise_on_error = True
nb_execution_timeout = 600
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

html_theme = "pydata_sphinx_theme"
html_title = f"higsym {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []
