"""Sphinx configuration: the documentation site, built from docs/*.md and the docstrings.

Build it with ``python -m sphinx -W -b html docs docs/_build/html`` (the test suite does,
warnings as errors: ``tests/test_docs_site.py``).
"""

project = "polhom_logic"
author = "the polhom_logic authors"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "numpydoc", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "img/*.md"]
myst_heading_anchors = 3
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False,
                           # scikit-learn's generated metadata-routing methods cite its own glossary
                           "exclude-members": "set_fit_request, set_transform_request, set_predict_request, "
                                              "set_score_request, set_output"}
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
html_theme = "alabaster"
suppress_warnings = ["myst.xref_missing"]
