"""The documentation site (Sphinx: the pages of docs/ and the API reference from the docstrings) builds without a warning."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("myst_parser")

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_docs_site_builds_with_warnings_as_errors(tmp_path):
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build", "_api"))   # autosummary writes its stubs here
    out = tmp_path / "html"
    run = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(src), str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-4000:]
    assert (out / "index.html").exists() and (out / "api.html").exists()
    api = (out / "_api" / "polhom_logic.utility.lattice.html").read_text()
    assert "abstract_lattice" in api and "Parameters" in api       # numpydoc rendered the sections
