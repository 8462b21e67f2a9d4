"""The documentation site (Sphinx: the pages of docs/ and the API reference from the docstrings) builds without a warning."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")

DOCS = Path(__file__).resolve().parents[1] / "docs"

#: Sphinx's "dummy" builder reads, resolves and checks every page as the HTML builder does (every warning of
#: the site is raised there) but writes nothing: a fifth of the build's time saved. The API page's resolved
#: document is kept to check that numpydoc rendered its sections.
BUILD = """
import json, sys
from sphinx.application import Sphinx
src, out = sys.argv[1], sys.argv[2]
app = Sphinx(src, src, out, out + "/.doctrees", "dummy", status=None, warningiserror=True, keep_going=True)
pages = {}
app.connect("doctree-resolved", lambda app, doctree, name: pages.__setitem__(name, doctree.astext()))
app.build()
print(json.dumps({"status": app.statuscode, "api": pages.get("_api/polhom_logic.utility.lattice", ""),
                  "pages": sorted(pages)}))
"""


def test_docs_site_builds_with_warnings_as_errors(tmp_path):
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build", "_api"))   # autosummary writes its stubs here
    run = subprocess.run([sys.executable, "-c", BUILD, str(src), str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-4000:]
    built = json.loads(run.stdout.splitlines()[-1])
    assert built["status"] == 0, run.stderr[-4000:]
    assert {"index", "api"} <= set(built["pages"])
    assert "abstract_lattice" in built["api"] and "Parameters" in built["api"]     # numpydoc rendered the sections
