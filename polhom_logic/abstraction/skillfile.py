"""Skill files: a general policy and its lattice as versioned JSON (``schema: "polhom_logic.skill"``), written atomically, read without evaluating anything.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Chapter 4 (Definitions 3 and 4: what a general policy holds).
"""

from __future__ import annotations

import math
import os

from .._io import atomic_write_json, check_header, read_json, validate_schema
from ..exceptions import ParameterError, SkillFormatError
from ..rules import ruleset_from_json, ruleset_to_json
from .general import TOP, AbstractState, GeneralPolicy, LatticeNode, PolicyMapping

__all__ = ["SKILL_SCHEMA", "SKILL_VERSION", "SKILL_VERSIONS", "skill_to_json", "skill_from_json", "save_skill", "load_skill"]

SKILL_SCHEMA = "polhom_logic.skill"


SKILL_VERSION = 2


#: skill file versions this library reads (version 1: one general policy, no lattice)
SKILL_VERSIONS = (1, 2)


# ---------------------------------------------------------------------- JSON
def skill_to_json(gp: GeneralPolicy) -> dict:
    """The versioned JSON document of a general policy and its lattice (what :func:`save_skill` writes).

    Parameters
    ----------
    gp : GeneralPolicy

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> doc = skill_to_json(load_reach_door_lattice())
    >>> doc["schema"], doc["version"], [n["id"] for n in doc["lattice"]]
    ('polhom_logic.skill', 2, ['n1', 'n2'])
    """
    top = {b.id for b in gp.states}
    for where, ids, maps in [("the general policy", top, {m.name: m.h for m in gp.mappings})] + [
            (f"lattice node {n.id}", {b.id for b in n.states}, n.h) for n in gp.levels]:
        for name, h in maps.items():
            bad = next(((st, a) for st, a in h.items() if a not in ids), None)
            if bad is not None:           # the reader would refuse the file: say so before it is written
                raise ParameterError(f"gp: {where} maps state {bad[0]} of {name!r} to {bad[1]!r}, which is not one of "
                                     f"its abstract states")
    return {
        "schema": SKILL_SCHEMA,
        "version": SKILL_VERSION,
        "grammar": gp.grammar,
        "epsilon": gp.epsilon,
        "rules": ruleset_to_json(gp.ruleset),
        "states": [_state_json(b) for b in gp.states],
        "policies": [{"name": m.name, "file": m.file, "sha256": m.sha256, "info": m.info,
                      "g": dict(sorted(m.g.items())),
                      "h": [[s, m.h[s]] + list(m.where.get(s, ())) for s in sorted(m.h)]} for m in gp.mappings],
        "search": gp.search,
        "name": gp.name,
        "lattice": [{"id": n.id, "parent": n.parent, "policies": list(n.policies), "gain": n.gain, "search": n.search,
                     "states": [_state_json(b) for b in n.states],
                     "h": {nm: [[s, h[s]] + list(n.where.get(nm, {}).get(s, ())) for s in sorted(h)]
                           for nm, h in sorted(n.h.items())}} for n in gp.levels],
    }


def _state_json(b: AbstractState) -> dict:
    return {"id": b.id, "action": b.action, "goal": b.is_goal, "transitions": {k: b.transitions[k] for k in sorted(b.transitions)}}


def save_skill(gp: GeneralPolicy, path: str | os.PathLike) -> None:
    """Write a general policy as versioned JSON, atomically (equal policies give byte-identical files).

    Parameters
    ----------
    gp : GeneralPolicy
        With its lattice, if it has one (skill file version 2).
    path : str or os.PathLike

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_skill(load_reach_door_skill(), os.path.join(d, "reach_door.json"))
    ...     load_skill(os.path.join(d, "reach_door.json")).name
    'reach_door'
    """
    atomic_write_json(path, skill_to_json(gp))


def _fail(src, where, msg):
    return SkillFormatError(f"{src}: {where}: {msg}")


def _read_state(source, p, b, ruleset, ids) -> AbstractState:
    if not isinstance(b, dict) or set(b) != {"id", "action", "goal", "transitions"}:
        raise _fail(source, p, "expected an object with id, action, goal, transitions")
    if not isinstance(b["id"], str) or b["id"] not in ruleset.rules:
        raise _fail(source, p + ".id", f"expected the id of a rule in $.rules, got {b['id']!r}")
    if b["id"] in ids:
        raise _fail(source, p + ".id", f"abstract state {b['id']!r} appears twice")
    ids.add(b["id"])
    if not isinstance(b["goal"], bool):
        raise _fail(source, p + ".goal", "expected true or false")
    if not (b["action"] is None if b["goal"] else isinstance(b["action"], str)):
        raise _fail(source, p + ".action", "expected an action name (null for the goal)")
    tr = b["transitions"]
    if not isinstance(tr, dict) or not all(isinstance(k, str) and not isinstance(v, bool) and isinstance(v, (int, float))
                                           and math.isfinite(v) and 0 <= v <= 1 for k, v in tr.items()):
        raise _fail(source, p + ".transitions", "expected an object of abstract state ids to probabilities in [0, 1]")
    return AbstractState(b["id"], b["action"], dict(tr), b["goal"])


#: At most this many values describe a mapped state in a skill file.
MAX_DESCRIBE = 16


def _read_h(source, p, pairs, ids) -> tuple[dict, dict]:
    h, where = {}, {}
    if not isinstance(pairs, list):
        raise _fail(source, p, "expected a list of [state, abstract state] pairs")
    for j, pair in enumerate(pairs):
        if (not isinstance(pair, list) or not 2 <= len(pair) <= 2 + MAX_DESCRIBE or not isinstance(pair[0], int)
                or isinstance(pair[0], bool) or pair[0] < 0 or not isinstance(pair[1], str)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pair[2:])):
            raise _fail(source, f"{p}[{j}]", f"expected [state id, abstract state id, then up to {MAX_DESCRIBE} numbers "
                                             f"describing the state (x, y, o, floor in a grid world)], got {pair!r:.200}")
        if pair[1] not in ids:
            raise _fail(source, f"{p}[{j}]", f"maps state {pair[0]} to {pair[1]!r}, which is not one of the abstract "
                                             f"states it may map to")
        if pair[0] in h:
            raise _fail(source, f"{p}[{j}]", f"state {pair[0]} is mapped twice")
        h[pair[0]] = pair[1]
        where[pair[0]] = tuple(pair[2:])
    return h, where


def skill_from_json(data, *, source: str = "<json>") -> GeneralPolicy:
    """Rebuild a :class:`GeneralPolicy`, validating every field; nothing is evaluated.

    Reads skill files of every version in :data:`SKILL_VERSIONS` (a version 1 file is a
    general policy without a lattice).

    Parameters
    ----------
    data : dict
    source : str
        Named in errors.

    Returns
    -------
    GeneralPolicy

    Raises
    ------
    SkillFormatError
        Naming ``source`` and the JSON path of the first fault.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> doc = skill_to_json(load_reach_door_skill())
    >>> skill_from_json(doc).name
    'reach_door'
    >>> doc["version"] = 7
    >>> skill_from_json(doc, source="s.json")
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.SkillFormatError: s.json: $.version: expected one of 1, 2 (the skill file versions this library reads), got 7
    """
    if isinstance(data, dict) and data.get("version") in SKILL_VERSIONS and not isinstance(data.get("version"), bool):
        version = data["version"]
    else:
        version = SKILL_VERSION
        if isinstance(data, dict) and data.get("schema") == SKILL_SCHEMA:
            raise _fail(source, "$.version", f"expected one of {', '.join(map(str, SKILL_VERSIONS))} "
                        f"(the skill file versions this library reads), got {data.get('version')!r:.80}")
    check_header(data, schema=SKILL_SCHEMA, version=version, error=SkillFormatError, source=source)
    validate_schema(data, "skill", SkillFormatError, source)
    if version == 1 and "lattice" in data:
        raise _fail(source, "$.lattice", "a version 1 skill file has no lattice (version 2 files do)")
    eps = data.get("epsilon")
    if isinstance(eps, bool) or not isinstance(eps, (int, float)) or not 0 <= eps < 1:
        raise _fail(source, "$.epsilon", f"expected a number in [0, 1), got {eps!r}")
    grammar = data.get("grammar")
    if not isinstance(grammar, str):
        raise _fail(source, "$.grammar", "expected a string")
    ruleset = ruleset_from_json(data.get("rules"), source=source, root="$.rules")
    states_in = data.get("states")
    if not isinstance(states_in, list) or not states_in:
        raise _fail(source, "$.states", "expected a non-empty list")
    ids: set = set()
    states = [_read_state(source, f"$.states[{i}]", b, ruleset, ids) for i, b in enumerate(states_in)]
    if sum(b.is_goal for b in states) != 1:
        raise _fail(source, "$.states", "expected exactly one goal state")
    pols_in = data.get("policies")
    if not isinstance(pols_in, list):
        raise _fail(source, "$.policies", "expected a list")
    mappings, names = [], set()
    top_ids = set(ids)
    for i, m in enumerate(pols_in):
        p = f"$.policies[{i}]"
        if not isinstance(m, dict) or set(m) != {"name", "file", "sha256", "info", "g", "h"}:
            raise _fail(source, p, "expected an object with name, file, sha256, info, g, h")
        if not isinstance(m["name"], str) or not isinstance(m["info"], dict) or any(not isinstance(k, str) for k in m["info"]):
            raise _fail(source, p, "name must be a string and info an object")
        if m["name"] in names:
            raise _fail(source, p + ".name", f"policy {m['name']!r} appears twice")
        names.add(m["name"])
        for k in ("file", "sha256"):
            if m[k] is not None and not isinstance(m[k], str):
                raise _fail(source, f"{p}.{k}", "expected a string or null")
        g = m["g"]
        if not isinstance(g, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in g.items()):
            raise _fail(source, p + ".g", "expected an object of action names to abstract action names")
        h, where = _read_h(source, p + ".h", m["h"], top_ids)
        mappings.append(PolicyMapping(m["name"], h, dict(g), m["file"], m["sha256"], m["info"], where))
    levels, node_policies = [], {TOP: names}
    for i, n in enumerate(data.get("lattice", [])):
        p = f"$.lattice[{i}]"
        if n["id"] in node_policies:
            raise _fail(source, p + ".id", f"node {n['id']!r} appears twice (or is named {TOP!r})")
        if n["parent"] not in node_policies:
            raise _fail(source, p + ".parent", f"expected {TOP!r} or a node listed before it, got {n['parent']!r}")
        pols = list(n["policies"])
        if len(set(pols)) != len(pols) or not set(pols) <= node_policies[n["parent"]]:
            raise _fail(source, p + ".policies", f"expected distinct policies of its parent {n['parent']!r}, got {pols}")
        node_policies[n["id"]] = set(pols)
        nstates = [_read_state(source, f"{p}.states[{j}]", b, ruleset, ids) for j, b in enumerate(n["states"])]
        if any(b.is_goal for b in nstates):
            raise _fail(source, p + ".states", "a lattice node adds no goal state (the goal is the top's)")
        h, where = {}, {}
        for nm, pairs in n["h"].items():
            if nm not in node_policies[n["id"]]:
                raise _fail(source, f"{p}.h", f"maps policy {nm!r}, which is not one of the node's policies")
            h[nm], where[nm] = _read_h(source, f"{p}.h.{nm}", pairs, {b.id for b in nstates})
        levels.append(LatticeNode(n["id"], n["parent"], pols, nstates, h, where, n["gain"], dict(n["search"])))
    for i, b in enumerate(states + [b for n in levels for b in n.states]):
        bad = [k for k in b.transitions if k not in ids]
        if bad:
            raise _fail(source, f"$.states[{i}].transitions" if i < len(states) else "$.lattice",
                        f"abstract state {b.id!r} moves into unknown abstract state {bad[0]!r}")
    search = data.get("search", {})
    if not isinstance(search, dict):
        raise _fail(source, "$.search", "expected an object")
    return GeneralPolicy(states, ruleset, mappings, float(eps), grammar, search, data.get("name", ""), levels)


def load_skill(path: str | os.PathLike) -> GeneralPolicy:
    """Read a general policy written by :func:`save_skill` (skill file versions 1 and 2).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    GeneralPolicy

    Raises
    ------
    SkillFormatError
        Naming the file and the JSON path of the first fault; nothing in the file is evaluated.

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_skill(load_reach_door_lattice(), os.path.join(d, "s.json"))
    ...     [n.id for n in load_skill(os.path.join(d, "s.json")).levels]
    ['n1', 'n2']
    """
    return skill_from_json(read_json(path, SkillFormatError), source=str(path))
