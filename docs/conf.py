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
# types are in each numpydoc Parameters section; signatures without them read as numpy's and
# scikit-learn's do, and the site builds a fifth faster (formatting every annotation)
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
html_theme = "alabaster"
suppress_warnings = ["myst.xref_missing"]


def _cache_numpydoc_template():
    """numpydoc compiles its docstring template anew for every object (a third of this build);
    compile it once. The rendered pages are the same."""
    import numpydoc.docscrape_sphinx as sphinx_doc

    class _OnceCompiled(sphinx_doc.SandboxedEnvironment):
        _compiled: dict = {}

        def get_template(self, name, *args, **kwargs):
            if name not in self._compiled:
                self._compiled[name] = super().get_template(name, *args, **kwargs)
            return self._compiled[name]

    sphinx_doc.SandboxedEnvironment = _OnceCompiled


_cache_numpydoc_template()
