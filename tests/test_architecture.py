"""Imports flow one way along the pipeline of docs/architecture.md."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "polhom_logic"

# stage order; a module may import only from stages at its own rank or lower
RANK = {
    "exceptions": 0, "_io": 0, "_text": 0, "_arrays": 0, "_parallel": 0, "kernels": 0, "schemas": 0,
    "domain": 1,
    "learning": 2,
    "policy": 3,
    "features": 4,
    "rules": 5,
    "abstraction": 6,
    "utility": 7,
    "memory": 7,
    "reuse": 8,
    "experiments": 9,
    "datasets": 9,
    "plots": 9,
    "report": 9,
    "envs": 10,
    "gymnasium_env": 10,
    "minigrid": 10,
    "skill_wrapper": 10,
    "cli": 11,
}


def _stage(module: str) -> str:
    return module.split(".")[0]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PKG).with_suffix("")
    pkg_parts = list(rel.parts[:-1])
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg_parts[: len(pkg_parts) - node.level + 1] if node.level > 1 else pkg_parts
                mod = ".".join(base + ([node.module] if node.module else []))
                if mod:
                    out.add(mod)
                else:
                    out.update(a.name for a in node.names)
            elif node.module and node.module.startswith("polhom_logic."):
                out.add(node.module.split(".", 1)[1])
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("polhom_logic."):
                    out.add(a.name.split(".", 1)[1])
    return out


def test_every_module_has_a_stage():
    for path in PKG.rglob("*.py"):
        top = path.relative_to(PKG).parts[0].removesuffix(".py")
        if top != "__init__":
            assert top in RANK, f"{path} belongs to no stage of docs/architecture.md"


def test_imports_flow_one_way():
    bad = []
    for path in PKG.rglob("*.py"):
        top = path.relative_to(PKG).parts[0].removesuffix(".py")
        if top == "__init__":
            continue
        for mod in _imports(path):
            stage = _stage(mod)
            if stage in RANK and RANK[stage] > RANK[top]:
                bad.append(f"{path.relative_to(PKG)} imports {mod}")
    assert not bad, "imports against the pipeline: " + "; ".join(bad)


def test_every_subpackage_ships_in_the_wheel():
    import tomllib
    listed = set(tomllib.loads((PKG.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"polhom_logic." + ".".join(p.parent.relative_to(PKG).parts) if p.parent != PKG else "polhom_logic"
             for p in PKG.rglob("__init__.py")}
    assert found <= listed, f"subpackages missing from pyproject.toml [tool.setuptools] packages: {sorted(found - listed)}"


def test_every_raised_error_is_also_a_builtin_error():
    """No bare PolhomError: each error the package raises is a subclass that also derives from a built-in."""
    import polhom_logic.exceptions as ex
    bare = []
    for path in PKG.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) and isinstance(node.exc.func, ast.Name):
                name = node.exc.func.id
                if name == "PolhomError" or name in ("ValueError", "TypeError"):
                    bare.append(f"{path.relative_to(PKG)}:{node.lineno} raises {name}")
    assert not bare, "; ".join(bare)
    for name in ex.__all__:
        cls = getattr(ex, name)
        assert cls is ex.PolhomError or any(b.__module__ == "builtins" and b is not Exception for b in cls.__mro__[1:-2]), name


def _modules_loaded_by(*statements: str) -> list[list[str]]:
    """Per statement, which of the abstraction's heavy libraries a fresh interpreter has imported after it
    (the interpreters run at once)."""
    import subprocess
    import sys
    heavy = ("sklearn", "sympy", "constraint", "scipy.stats", "matplotlib", "polhom_logic.abstraction", "polhom_logic.rules.model")
    procs = [subprocess.Popen([sys.executable, "-c", f"import sys\n{st}\nprint(' '.join(m for m in {heavy!r} if m in sys.modules))"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=PKG.parent) for st in statements]
    out = []
    for p in procs:
        stdout, stderr = p.communicate()
        assert p.returncode == 0, stderr[-2000:]
        out.append(stdout.split())
    return out


def test_a_worker_process_imports_only_the_stages_it_runs():
    """A process sent a task of experiments.tasks (learning a policy, learning runs with options) imports the
    domain, learning, policy-graph and reuse stages, not the abstraction's libraries (1.5 s per process); nor does
    the command line before a command runs (``polhom --help`` is quick), nor E1's driver before it abstracts, nor
    ``import polhom_logic``."""
    light = ("import polhom_logic.experiments.tasks", "import polhom_logic.experiments",
             "from polhom_logic.features import observations", "import polhom_logic.cli",
             "from polhom_logic.experiments import run_reuse", "import polhom_logic")
    *loaded, abstraction = _modules_loaded_by(*light, "import polhom_logic.abstraction")
    assert {st: mods for st, mods in zip(light, loaded) if mods} == {}
    assert {"sklearn", "sympy", "polhom_logic.abstraction"} <= set(abstraction)     # the check sees what is there


def test_not_fitted_error_is_made_once_and_is_scikit_learns_too():
    import pickle

    import sklearn.exceptions

    import polhom_logic
    import polhom_logic.exceptions as ex
    assert polhom_logic.NotFittedError is ex.NotFittedError is ex.NotFittedError
    assert issubclass(ex.NotFittedError, (sklearn.exceptions.NotFittedError)) and issubclass(ex.NotFittedError, ex.PolhomError)
    err = pickle.loads(pickle.dumps(ex.NotFittedError("not fitted")))
    assert type(err) is ex.NotFittedError and str(err) == "not fitted"
    assert "NotFittedError" in dir(polhom_logic.exceptions)


def test_parameter_errors_are_value_errors():
    import pytest

    from polhom_logic.domain import GridWorld
    from polhom_logic.learning import q_learning
    with pytest.raises(ValueError, match=r"^gamma: expected a discount in \(0, 1\), got 2$"):
        q_learning(GridWorld("e1_two_rooms"), gamma=2)


def test_the_suite_collects_without_the_gym_extra(tmp_path):
    import os
    import subprocess
    import sys
    (tmp_path / "gymnasium.py").write_text("raise ImportError('gymnasium is not installed (simulated)')\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:xdist", "-o", "addopts=", "--assert=plain",
                        "--doctest-modules", "--doctest-glob=*.md", "-p", "no:cacheprovider"],
                       cwd=PKG.parent, env=env, capture_output=True, text=True)
    assert r.returncode == 0 and "errors during collection" not in r.stdout, r.stdout[-2000:] + r.stderr[-2000:]
    assert "gymnasium_env.py" not in r.stdout          # its doctests are left out, not failed


#: The domain-independent core: every stage that takes any MDP. Its modules import nothing of the grid domain.
CORE = ("learning", "policy", "features", "rules", "abstraction", "utility", "memory", "reuse", "kernels", "domain.mdp",
        "domain.registry", "domain.tabular", "domain.graphs", "domain.gymnasium")
#: The grid domain's own second levels (rooms, stairways, CLEAN ROOMS), which live beside the generic reuse stage.
GRID_LAYER = ("reuse.hierarchy", "reuse.chores")
GRID_MODULES = ("domain.grid", "domain.gridmap", "domain.maps", "domain.tasks", "domain.world", "domain.bindings",
                "domain.generate")


def _grid_names() -> set[str]:
    import polhom_logic.domain as d
    return {n for n in d.__all__ if getattr(getattr(d, n), "__module__", "").startswith("polhom_logic.domain.grid")}


def test_the_core_imports_nothing_of_the_grid_domain():
    grid_names = _grid_names()
    bad = []
    for path in PKG.rglob("*.py"):
        mod = ".".join(path.relative_to(PKG).with_suffix("").parts).removesuffix(".__init__")
        if not mod.startswith(CORE) or mod.startswith(GRID_LAYER):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            for target in _imports_of(node, path):
                if target.startswith(GRID_MODULES):
                    bad.append(f"{mod} imports {target}")
                elif target == "domain":
                    bad += [f"{mod} imports domain.{a.name}" for a in node.names if a.name in grid_names]
    assert not bad, "grid-specific imports in the core: " + "; ".join(bad)


def _imports_of(node: ast.ImportFrom, path: Path) -> list[str]:
    parts = list(path.relative_to(PKG).with_suffix("").parts[:-1])
    if node.level:
        base = parts[: len(parts) - node.level + 1] if node.level > 1 else parts
        mod = ".".join(base + ([node.module] if node.module else []))
        return [mod] if mod else [a.name for a in node.names]
    if node.module and node.module.startswith("polhom_logic."):
        return [node.module.split(".", 1)[1]]
    return []


def test_the_grid_check_sees_a_grid_import(tmp_path):
    # the check above must be able to fail: a core-style module importing GridWorld is caught
    probe = PKG / "learning.py"
    node = ast.parse("from .domain import GridWorld").body[0]
    assert _imports_of(node, probe) == ["domain"] and "GridWorld" in _grid_names()
    node = ast.parse("from ..domain.grid.world import GridWorld").body[0]
    assert _imports_of(node, PKG / "policy" / "io.py")[0].startswith(GRID_MODULES)


def test_the_core_depends_on_one_json_schema_validator():
    # issue 31: the core required both jsonschema and jsonschema-rs; the compiled one is the `fast` extra
    import tomllib
    project = tomllib.loads((PKG.parent / "pyproject.toml").read_text())["project"]
    names = [d.split(">")[0].split("=")[0].split("<")[0].strip() for d in project["dependencies"]]
    assert [n for n in names if n.startswith("jsonschema")] == ["jsonschema"]
    assert any(d.startswith("jsonschema-rs") for d in project["optional-dependencies"]["fast"])


def test_files_are_checked_the_same_without_the_fast_extra(monkeypatch, tmp_path):
    import json
    import pytest
    from polhom_logic import _io
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.exceptions import PolicyFormatError
    from polhom_logic.policy import load_policy, policy_to_json
    monkeypatch.setattr(_io, "_fast_validator", lambda kind: None)
    doc = policy_to_json(load_reach_door_policies()[0])
    (tmp_path / "ok.json").write_text(json.dumps(doc))
    assert load_policy(tmp_path / "ok.json").number_of_nodes() == 846
    doc["graph"]["actions"] = []
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(PolicyFormatError, match=r"bad\.json: \$\.graph\.actions: \[\] should be non-empty"):
        load_policy(tmp_path / "bad.json")
