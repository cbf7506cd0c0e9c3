"""Sphinx configuration for the skslice documentation (``bash run.sh docs``)."""

import os
import sys

sys.path.insert(0, os.path.abspath(".."))
os.environ.setdefault("MPLBACKEND", "Agg")
# One OpenMP thread for the boosted trees of the library (set before sklearn loads). Its models
# are small; with two threads on a 2-core machine that is busy with anything else, their fits
# were measured 10-25x slower (OpenMP threads waiting on each other), one gallery example
# taking 10 minutes instead of 30 s.
os.environ.setdefault("OMP_NUM_THREADS", "1")

import skslice

project = "skslice"
author = "the skslice developers"
copyright = "2026, the skslice developers"
release = skslice.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

# The API pages' templates: `:template: class.rst` in api.rst finds _templates/class.rst (a
# name autosummary does not find falls back to its bare default, without the members).
templates_path = ["_templates"]
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
default_role = "literal"

# API reference: one generated page per public name (docs/generated/, not committed).
autosummary_generate = True
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

# numpydoc validation: a docstring problem of a documented public name is a warning, an error
# under -W. Enforced: every numpydoc check except
#   SA01 (a See Also section everywhere), ES01 (an extended summary for every method), EX01 (an
#   Examples section for every method and property, whose use the class's example shows; every
#   public class and function has one, checked by _check_examples below): useful where they
#   fit, noise where they do not;
#   RT02 (a Returns entry holds only the type): named returns ("self : object", "X_out :
#   ndarray of shape ...") are numpydoc's own convention and the one used here.
# So parameters are documented and described (PR01-PR10), Returns/Yields are present and
# described (RT01, RT03-RT05, YD01), sections are in order and well formed (GL01-GL10) and
# summaries are single imperative lines ending with a period (SS01-SS06).
numpydoc_validation_checks = {"all", "SA01", "ES01", "EX01", "RT02"}

# Gallery: every examples/plot_*.py runs at build time; a failing example fails the build.
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
}

html_theme = "pydata_sphinx_theme"
html_title = f"skslice {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_show_sourcelink = False


# docs/scaling.rst ("Scaling out") comes with its own branch. index.rst lists it; until the page
# exists, the entry is dropped from the toctree instead of failing the -W build.
def _optional_pages(app, docname, source):
    if docname == "index" and not os.path.exists(os.path.join(app.srcdir, "scaling.rst")):
        source[0] = source[0].replace("   scaling\n", "")


API_MODULES = (
    "skslice",
    "skslice.datasets",
    "skslice.scene",
    "skslice.training",
    "skslice.evaluation",
)


def _check_api_complete(app):
    """Warn (an error under -W) about a public name that docs/api.rst does not list."""
    import importlib
    import re

    from sphinx.util import logging

    with open(os.path.join(app.srcdir, "api.rst"), encoding="utf-8") as f:
        listed = set(re.findall(r"^\s+([A-Za-z_][A-Za-z0-9_]*)\s*$", f.read(), re.M))
        f.seek(0)
        listed |= set(re.findall(r"^\.\. data:: ([A-Za-z_][A-Za-z0-9_]*)", f.read(), re.M))
    for module in API_MODULES:
        for name in importlib.import_module(module).__all__:
            if name not in listed and not name.startswith("__"):
                logging.getLogger(__name__).warning(
                    "%s.%s is public (in __all__) but not in docs/api.rst: add it there",
                    module,
                    name,
                )


def _check_examples(app):
    """Warn (an error under -W) about a public class or function without an Examples section.

    numpydoc's EX01 would ask it of every method and property too; this asks it of what
    ``__all__`` exports.
    """
    import importlib
    import inspect

    from numpydoc.docscrape import NumpyDocString
    from sphinx.util import logging

    for module in API_MODULES:
        mod = importlib.import_module(module)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if not (inspect.isclass(obj) or inspect.isroutine(obj)):
                continue
            if not NumpyDocString(inspect.getdoc(obj) or "")["Examples"]:
                logging.getLogger(__name__).warning(
                    "%s.%s is public but its docstring has no Examples section", module, name
                )


def _skip_tuple_fields(app, what, name, obj, skip, options):
    """Leave out a NamedTuple's field accessors ("Alias for field number 0").

    The class's docstring describes its fields; the accessors' generated docstrings would
    repeat them without a description (and fail numpydoc's summary checks).
    """
    doc = getattr(obj, "__doc__", None) or ""
    if what == "class" and doc.startswith("Alias for field number "):
        return True
    return None


def setup(app):
    """Connect the page filter, the API checks (completeness, examples) and the member filter."""
    app.connect("source-read", _optional_pages)
    app.connect("autodoc-skip-member", _skip_tuple_fields)
    app.connect("builder-inited", _check_api_complete)
    app.connect("builder-inited", _check_examples)
