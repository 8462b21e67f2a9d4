"""Every LaTeX output compiles with a real engine (pdflatex, shell escape off); skipped only where none exists."""

import shutil
import subprocess

import pytest

from polhom_logic.abstraction import abstract_policies, save_skill
from polhom_logic.cli import main
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.rules import Literal, Rule, export_ruleset, to_latex

ENGINE = shutil.which("pdflatex")
pytestmark = pytest.mark.skipif(ENGINE is None, reason="no LaTeX engine (Debian: texlive-latex-base)")


def _compiles(tmp_path, body: str, name: str = "doc") -> None:
    tex = tmp_path / f"{name}.tex"
    tex.write_text("\\documentclass{article}\n\\usepackage{amsmath}\n\\begin{document}\n" + body + "\n\\end{document}\n",
                   encoding="utf-8")
    r = subprocess.run([ENGINE, "-interaction=nonstopmode", "-halt-on-error", "-no-shell-escape", tex.name],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:]


@pytest.fixture(scope="module")
def general():
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in (GridWorld("e4_types_open", ReachDoor(goal=g)) for g in (0, 1))]
    return abstract_policies(graphs, max_states=25).general


def test_rule_exports_compile(tmp_path, general):
    feats = {f.name: f for f in general.ruleset.features}
    rules = list(general.ruleset.rules.values())
    body = ["\\[" + export_ruleset(general.ruleset, "latex") + "\\]"]
    body += [f"${to_latex(r)}$\n\n${to_latex(r, feats)}$\n" for r in rules]     # names, and the expressions
    _compiles(tmp_path, "\n".join(body))


def test_odd_feature_names_compile(tmp_path):
    names = ["(DTR − DTF)", "a_b&c%$#{}~^\\", "|DTF| < |DTR|", "¬(BB ∨ BBR)", "x·y×z ≤ 2 ≥ 1", "naïve"]
    rule = Rule.conjunction([Literal(n, "<=", 2, True) for n in names[:3]] + [Literal(n, "is", False) for n in names[3:]])
    _compiles(tmp_path, f"${to_latex(rule)}$")


def test_inspect_and_experiment_tex_files_compile(tmp_path, general, capsys):
    skill = tmp_path / "skill.json"
    save_skill(general, skill)
    assert main(["inspect", str(skill), "--format", "latex"]) == 0
    _compiles(tmp_path, capsys.readouterr().out, "inspect")
    from polhom_logic.experiments.common import write_general
    files = write_general(general, tmp_path / "general", "reach_door", regions=False)
    body = open(files["rules_latex"], encoding="utf-8").read()
    _compiles(tmp_path, "\\[" + body + "\\]", "experiment")
