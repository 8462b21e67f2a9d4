"""The skills and concepts memory (thesis Ch. 6): general policies an agent keeps over its lifetime.

A store is a folder::

    STORE/index.json          what the store holds (schema "polhom_logic.store", version 1)
    STORE/skills/NAME.json    one skill file (a general policy) per skill

``index.json`` lists every skill (file, SHA-256, grammar, epsilon, abstract states, base
policies) and every *concept*: a feature some skill's rules use, identified by its
expression tree (so the same concept learned twice is one), with where it is used —
``[skill, abstract state]`` pairs. Every write is atomic (skill file first, then the
index), so a crash never leaves an index pointing at a half-written skill.

Examples
--------
>>> import tempfile
>>> from polhom_logic.domain import GridWorld, ReachDoor
>>> from polhom_logic.learning import value_iteration
>>> from polhom_logic.policy import policy_graph
>>> from polhom_logic.abstraction import abstract_policies
>>> from polhom_logic.datasets import load_reach_door_policies
>>> graphs = load_reach_door_policies()      # the two doors of e4_types_open, optimal
>>> gp = abstract_policies(graphs, max_states=5).general
>>> store = SkillStore(tempfile.mkdtemp() + "/store", create=True)
>>> store.add("reach_door", gp)
>>> store.names(), store.load("reach_door").state("S1").action
(['reach_door'], 'FORWARD')
>>> store.concepts()["ADFG"]["used_by"][:2]
[['reach_door', 'goal'], ['reach_door', 'S1']]
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

from ._io import atomic_write_json, atomic_write_text, check_header, loads_json, read_json, validate_schema
from .abstraction.general import GeneralPolicy
from .abstraction.skillfile import skill_from_json, skill_to_json
from .exceptions import ParameterError, SkillFormatError

__all__ = ["SkillStore", "STORE_SCHEMA", "STORE_VERSION"]

STORE_SCHEMA = "polhom_logic.store"
STORE_VERSION = 1
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
_SHA = re.compile(r"^[0-9a-f]{64}$")
_ENTRY = {"file": str, "sha256": str, "grammar": str, "epsilon": (int, float), "abstract_states": int, "policies": list}
_KIND_NAMES = {str: "a string", (int, float): "a number", int: "an integer", list: "a list"}


def _loads(data: bytes, path: Path):
    return loads_json(data, SkillFormatError, str(path))


class SkillStore:
    """A persisted store of general policies and the concepts their rules use.

    Parameters
    ----------
    path : str or Path
        The store's folder.
    create : bool, default False
        Create an empty store when the folder has none.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     store = SkillStore(d, create=True)
    ...     store.add("reach_door", load_reach_door_skill())
    ...     store.names(), store.load("reach_door").name
    (['reach_door'], 'reach_door')
    """

    def __init__(self, path: str | os.PathLike, *, create: bool = False):
        self.path = Path(path)
        self._index_path = self.path / "index.json"
        if not self._index_path.exists():
            if not create:
                raise ParameterError(f"{self.path}: no skill store here (expected {self._index_path}); "
                                  "'polhom skills add' creates one, as does SkillStore(path, create=True)")
            atomic_write_json(self._index_path, {"schema": STORE_SCHEMA, "version": STORE_VERSION, "skills": {}, "concepts": {}})
        self._index = self._read_index()

    # ------------------------------------------------------------------ index
    def _read_index(self) -> dict:
        src = str(self._index_path)
        data = check_header(read_json(self._index_path, SkillFormatError), schema=STORE_SCHEMA, version=STORE_VERSION,
                            error=SkillFormatError, source=src)
        validate_schema(data, "store", SkillFormatError, src)
        if not isinstance(data.get("skills"), dict) or not isinstance(data.get("concepts"), dict):
            raise SkillFormatError(f"{src}: $: expected 'skills' and 'concepts' objects")
        for name, entry in data["skills"].items():
            where = f"{src}: $.skills[{json.dumps(name)}]"
            if not _NAME.match(name):
                raise SkillFormatError(f"{where}: expected a skill name of letters, digits, '_', '-' or '.'")
            if not isinstance(entry, dict):
                raise SkillFormatError(f"{where}: expected an object, got {type(entry).__name__}")
            for key, kind in _ENTRY.items():
                if not isinstance(entry.get(key), kind) or isinstance(entry.get(key), bool):
                    raise SkillFormatError(f"{where}.{key}: expected {_KIND_NAMES[kind]}, got {entry.get(key)!r:.60}")
            if entry["file"] != f"skills/{name}.json":
                raise SkillFormatError(f"{where}.file: expected 'skills/{name}.json' (a stored skill's file is inside "
                                       f"the store), got {entry['file']!r:.80}")
            if not _SHA.match(entry["sha256"]):
                raise SkillFormatError(f"{where}.sha256: expected 64 hex digits, got {entry['sha256']!r:.80}")
        for name, c in data["concepts"].items():
            where = f"{src}: $.concepts[{json.dumps(name)}]"
            if not isinstance(c, dict):
                raise SkillFormatError(f"{where}: expected an object, got {type(c).__name__}")
            for key in ("text", "kind"):
                if not isinstance(c.get(key), str):
                    raise SkillFormatError(f"{where}.{key}: expected a string, got {c.get(key)!r:.60}")
            if not isinstance(c.get("expr"), (str, dict)):       # a feature's expression tree (rules' JSON form)
                raise SkillFormatError(f"{where}.expr: expected an expression tree, got {c.get('expr')!r:.60}")
            used = c.get("used_by")
            if not isinstance(used, list) or not all(isinstance(u, list) and len(u) == 2 and all(isinstance(v, str) for v in u)
                                                     for u in used):
                raise SkillFormatError(f"{where}.used_by: expected a list of [skill, abstract state] pairs, got {used!r:.60}")
        return data

    def _file(self, name: str) -> Path:
        """The stored skill's file: always ``STORE/skills/NAME.json`` (the index cannot point elsewhere)."""
        p = self.path / "skills" / f"{name}.json"
        if p.is_symlink() or not p.resolve().is_relative_to((self.path / "skills").resolve()):
            raise SkillFormatError(f"{p}: the stored skill file leads outside the store (a symbolic link)")
        return p

    def _read(self, name: str) -> bytes:
        """A stored skill file's bytes, checked against the SHA-256 the index records."""
        p = self._file(name)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise SkillFormatError(f"{p}: cannot read stored skill ({exc.strerror or exc})") from None
        if hashlib.sha256(data).hexdigest() != self._index["skills"][name]["sha256"]:
            raise SkillFormatError(f"{p}: the file does not match the SHA-256 recorded in {self._index_path}")
        return data

    def _write_index(self) -> None:
        self._index["concepts"] = self._concepts_from_skills()
        atomic_write_json(self._index_path, self._index)

    def _concepts_from_skills(self) -> dict:
        concepts: dict = {}
        by_tree: dict = {}
        for name in sorted(self._index["skills"]):
            path = self._file(name)
            doc = _loads(self._read(name), path)
            skill_from_json(doc, source=str(path))      # the neighbour is checked before its rules are read
            rules = doc["rules"]
            for feat in rules["features"]:
                tree = json.dumps(feat["expr"], sort_keys=True)
                cname = by_tree.get(tree)
                if cname is None:
                    cname = feat["name"]
                    while cname in concepts:
                        cname += "'"
                    by_tree[tree] = cname
                    concepts[cname] = {"text": feat.get("text", feat["name"]), "kind": feat["kind"], "expr": feat["expr"],
                                       "used_by": []}
                for r in rules["rules"]:
                    if any(c["feature"] == feat["name"] for conj in r["any"] for c in conj):
                        concepts[cname]["used_by"].append([name, r["id"]])
        return concepts

    # ------------------------------------------------------------------ operations
    def names(self) -> list[str]:
        """The stored skills' names, sorted."""
        return sorted(self._index["skills"])

    def info(self, name: str) -> dict:
        """The index entry of one skill."""
        self._need(name)
        return dict(self._index["skills"][name])

    def add(self, name: str, skill, *, replace: bool = False) -> None:
        """Store ``skill`` (a :class:`GeneralPolicy` or a skill file's path) under ``name``."""
        if not isinstance(name, str) or not _NAME.match(name):
            raise ParameterError(f"name: expected letters, digits, '_', '-' or '.' (at most 64, starting with a letter or digit), got {name!r}")
        if name in self._index["skills"] and not replace:
            raise ParameterError(f"{self.path}: a skill called {name!r} is stored already (pass replace=True to overwrite it)")
        if isinstance(skill, GeneralPolicy):
            doc = skill_to_json(skill)
        else:
            doc = read_json(skill, SkillFormatError)
            skill_from_json(doc, source=str(skill))      # validate before storing
        doc["name"] = name                               # a stored skill knows the name it is stored under
        text = json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n"
        rel = f"skills/{name}.json"
        atomic_write_text(self.path / rel, text)
        self._index["skills"][name] = {
            "file": rel, "sha256": hashlib.sha256(text.encode()).hexdigest(), "grammar": doc["grammar"],
            "epsilon": doc["epsilon"], "abstract_states": len(doc["states"]),
            "policies": [p["name"] for p in doc["policies"]],
        }
        self._write_index()

    def remove(self, name: str) -> None:
        """Forget a skill (its file is deleted after the index no longer lists it)."""
        self._need(name)
        p = self._file(name)
        self._index["skills"].pop(name)
        self._write_index()
        try:
            p.unlink()
        except FileNotFoundError:
            pass

    def load(self, name: str) -> GeneralPolicy:
        """The stored general policy ``name`` (its file is checked against the recorded SHA-256)."""
        self._need(name)
        p = self._file(name)
        return skill_from_json(_loads(self._read(name), p), source=str(p))

    def check(self, *, repair: bool = False) -> dict:
        """What is wrong with the store: ``{"orphans", "temporary", "missing", "mismatched"}`` (lists of paths).

        *Orphans* are files in ``skills/`` that the index does not list (a killed
        ``add`` leaves one), *temporary* files are the hidden ``.*.tmp`` files of
        interrupted atomic writes, *missing* and *mismatched* are listed skills whose file
        is gone or no longer matches its SHA-256. With ``repair=True`` orphans and
        temporary files are deleted (nothing outside the store is ever touched; a listed
        skill is never deleted).
        """
        listed = {f"{name}.json" for name in self._index["skills"]}
        report: dict = {"orphans": [], "temporary": [], "missing": [], "mismatched": []}
        for folder in (self.path, self.path / "skills"):
            if not folder.is_dir() or folder.is_symlink():
                continue
            for p in sorted(folder.iterdir()):
                if p.name.startswith(".") and p.name.endswith(".tmp"):
                    report["temporary"].append(p)
                elif folder.name == "skills" and folder != self.path and p.name not in listed:
                    report["orphans"].append(p)
        for name in self.names():
            p = self.path / "skills" / f"{name}.json"
            if not p.is_file():
                report["missing"].append(p)
            else:
                try:
                    self._read(name)
                except SkillFormatError:
                    report["mismatched"].append(p)
        if repair:
            for p in report["orphans"] + report["temporary"]:
                if p.is_file() or p.is_symlink():
                    p.unlink()
        return {k: [str(p) for p in v] for k, v in report.items()}

    def concepts(self) -> dict:
        """Every concept (feature) the stored skills' rules use, with where: ``{name: {text, kind, expr, used_by}}``."""
        return {k: dict(v) for k, v in self._index["concepts"].items()}

    def _need(self, name: str) -> None:
        if name not in self._index["skills"]:
            raise ParameterError(f"{self.path}: no skill called {name!r} (stored: {', '.join(self.names()) or 'none'})")
