"""Every public function and class documents its parameters, what it returns, and an example that runs.

numpydoc's validator checks the sections (PR01: a parameter not documented; PR02: a
documented parameter that does not exist; RT01: no Returns; EX01: no Examples; GL08: no
docstring); the examples themselves run as doctests (``--doctest-modules``). "Public" is
what a module lists in ``__all__``. The compiled kernels are numba dispatchers, which
the validator cannot introspect: their docstrings are read from the source.
"""

from __future__ import annotations

import ast
import enum
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

import polhom_logic  # noqa: E402

CODES = {"GL08", "PR01", "PR02", "RT01", "EX01"}
SKIP_MODULES = {"polhom_logic.envs.gymnasium_env", "polhom_logic.envs.skill_wrapper", "polhom_logic.envs.minigrid_mdp",
                "polhom_logic.gymnasium_env", "polhom_logic.skill_wrapper"}   # the gym extra; checked below when present


def _public():
    seen, out = set(), []
    names = ["polhom_logic"] + [m.name for m in pkgutil.walk_packages(polhom_logic.__path__, "polhom_logic.")]
    for name in sorted(names):
        if name.split(".")[-1].startswith("_") or name in SKIP_MODULES:
            continue
        mod = importlib.import_module(name)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and id(obj) not in seen:
                seen.add(id(obj))
                out.append(f"{obj.__module__}.{obj.__qualname__}")
    return sorted(set(out))


PUBLIC = _public()


#: Public-looking names deliberately left out of ``__all__`` (and so of the checks below): the grammar's
#: parse-tree records and helpers one experiment module shares with another.
INTERNAL = {"polhom_logic.features.grammar." + n for n in ("Tok", "Sort", "Attribute", "Operator", "Production", "Named")} | {
    "polhom_logic.experiments.chores.call_ends", "polhom_logic.experiments.common.write_results",
    "polhom_logic.experiments.hierarchy.begin_houses", "polhom_logic.experiments.reuse.lattice_summary",
    "polhom_logic.policy.domain_record", "polhom_logic.policy.graph_skeleton", "polhom_logic.policy.policy_matrix_from_q"}


def test_every_public_looking_function_and_class_is_listed_and_so_checked():
    # issue 31: `len(PUBLIC) > 150` rewarded size; what matters is that nothing public escapes the checks below
    missed = []
    for info in pkgutil.walk_packages(polhom_logic.__path__, "polhom_logic."):
        name = info.name
        if any(p.startswith("_") for p in name.split(".")[1:]) or name in SKIP_MODULES or name.startswith("polhom_logic.cli"):
            continue
        mod = importlib.import_module(name)
        listed = set(getattr(mod, "__all__", []))
        missed += [f"{name}.{k}" for k, v in vars(mod).items() if not k.startswith("_") and k not in listed
                   and (inspect.isfunction(v) or inspect.isclass(v)) and v.__module__ == name
                   and f"{name}.{k}" not in INTERNAL]
    assert not missed, f"public but in no __all__ (so never checked): {missed}"


@pytest.mark.parametrize("qualname", PUBLIC)
def test_numpydoc_sections(qualname):
    res = numpydoc_validate.validate(qualname)
    errors = [(c, m) for c, m in res["errors"] if c in CODES]
    obj = importlib.import_module(qualname.rsplit(".", 1)[0])
    obj = getattr(obj, qualname.rsplit(".", 1)[1])
    if inspect.isclass(obj) and (issubclass(obj, enum.Enum) or getattr(obj, "_is_protocol", False)):
        errors = [(c, m) for c, m in errors if c != "PR01"]       # the Enum or Protocol machinery's own parameters
    assert not errors, f"{qualname}: " + "; ".join(f"{c} {m}" for c, m in errors)


def test_compiled_kernels_document_parameters_returns_and_examples():
    folder = Path(polhom_logic.__file__).parent / "kernels"
    init = ast.parse((folder / "__init__.py").read_text())
    public = next(ast.literal_eval(n.value) for n in init.body if isinstance(n, ast.Assign)
                  and any(getattr(t, "id", None) == "__all__" for t in n.targets))
    funcs = [n for path in sorted(folder.glob("*.py")) for n in ast.parse(path.read_text()).body
             if isinstance(n, ast.FunctionDef) and n.name in public]
    assert len(funcs) >= 6
    for f in funcs:
        doc = ast.get_docstring(f) or ""
        for section in ("Parameters\n", "Returns\n", "Examples\n"):
            assert section in doc, f"kernels.{f.name}: no {section.strip()} section"
        params = doc.split("Parameters\n", 1)[1].split("Returns\n", 1)[0]
        for a in f.args.args:
            assert a.arg in params, f"kernels.{f.name}: parameter {a.arg!r} not documented"


@pytest.mark.parametrize("qualname", ["polhom_logic.envs.gymnasium_env.GridWorldEnv", "polhom_logic.envs.skill_wrapper.SkillOptions",
                                      "polhom_logic.envs.minigrid_mdp.minigrid_mdp",
                                      "polhom_logic.envs.minigrid_mdp.minigrid_options"])
def test_the_gymnasium_modules_document_themselves(qualname):
    pytest.importorskip("gymnasium", exc_type=ImportError)
    res = numpydoc_validate.validate(qualname)
    assert not [e for e in res["errors"] if e[0] in CODES], [e for e in res["errors"] if e[0] in CODES]


def test_docs_api_lists_every_stages_public_names_once():
    # issue 31: the public API listed once (`__all__` per stage, documented in docs/api.md)
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text(encoding="utf-8")
    listed = dict(re.findall(r"^- \*\*`(polhom_logic\.[\w.]+)`\*\* \([^\n]*?\): (.*)$", text, flags=re.M))
    assert listed, "docs/api.md lists no stage"
    for module, names in listed.items():
        mod = importlib.import_module(module)
        assert re.findall(r"`(\w+)`", names) == list(mod.__all__), f"docs/api.md's list for {module} is not its __all__"
    stages = {"polhom_logic." + p for p in ("domain", "learning", "policy", "features", "rules", "abstraction", "utility",
                                             "memory", "reuse", "experiments", "kernels", "exceptions")}
    assert stages <= set(listed), f"docs/api.md lists no names for {sorted(stages - set(listed))}"
