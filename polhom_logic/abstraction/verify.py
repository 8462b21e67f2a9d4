"""The verifier: checks a general policy against base policy graphs, independently of the search.

It recomputes every feature from the general policy's own rule set, reads transitions
from the base graphs, and reports every violation of (thesis Chapter 4 and Section 6.3):

* **C1 actions** — the abstract action of ``h_i(s)`` is ``g_i`` of one of the policy's
  actions at ``s`` (a policy carries all its equally good actions; the general policy
  takes one of them);
* **C2 transitions** — under that action, the probability of moving into each block
  ``h_i^{-1}(b)`` equals ``T'(h_i(s), b)``, exactly (``epsilon = 0``, up to 1e-9) or
  within ``epsilon``;
* **C3 closure** — every successor of a mapped non-terminal state is mapped (exact), or
  the mass leaving the covered part is at most ``epsilon``;
* **C4 goal-based** — goal states map to the abstract goal and nothing else does; every
  non-goal abstract state reaches the goal with positive probability under ``T'``;
* **C5 rules are functions** — each mapped state satisfies its own abstract state's rule
  and no other.

Beside the stored mapping it checks **the rule-based mapping** — what an option executes:
at every state of every base policy where some rule holds, the first that holds (the goal
first, then in the order the states were found) names the abstract state. At a state the
stored mapping leaves out, that abstract state must satisfy C1–C3 too (the blocks read
through the rules), and the goal's rule must hold at goal states only (C4): a rule that
also holds where it was never fitted is checked where it acts.

Policies are paired with the skill's mappings by their recorded name (or the SHA-256 of
their file), not by position; a missing or extra policy is an error. A general policy
with a lattice is checked node by node, each node against its own policies
(:meth:`~polhom_logic.abstraction.GeneralPolicy.node`); violations name the node.

A lattice is then checked **as it executes**: an option decides by the most general node
whose rule holds (:attr:`~polhom_logic.abstraction.GeneralPolicy.decision_states`),
whichever policies that node was fitted to. At every non-terminal state of every base
policy where the goal's rule does not hold and some other rule does, the first such rule's
action must be one of the policy's actions there (C1 on the mapping the options run); a
violation names the deciding node, the policy and the state (with its ``x, y, o, floor``
where the policy has them). :attr:`VerificationReport.execution_precision` is the share of
those states where it is. Closure and the abstract transitions (C2, C3) are each node's,
checked above: across nodes the deciding blocks are not one homomorphic image.

Beside the violations it reports **rule precision**: of the base-policy states where
some non-goal rule holds (mapped or not), the share at which every such rule's action is
one of the policy's own actions there.
"""

from __future__ import annotations

import os
from collections import deque
from pathlib import Path
from dataclasses import dataclass, field, replace

import numpy as np

from ..exceptions import ParameterError
from .base import check_converged, prepare
from .general import TOP, GeneralPolicy

__all__ = ["Violation", "VerificationReport", "verify_homomorphism", "is_homomorphic", "pair_policies",
           "transfer_agreement"]

TOL = 1e-9


@dataclass(frozen=True)
class Violation:
    """One violated condition: which, where (policy, state, abstract state, lattice node) and how.

    Parameters
    ----------
    condition : str
        ``"C1"`` .. ``"C5"``.
    policy : str or None
        The base policy's name.
    state : int or None
        The state id in that policy.
    abstract : str or None
        The abstract state.
    detail : str
        What is wrong, in words.
    amount : float, optional
        By how much (C2, C3).
    node : str, optional
        The lattice node checked (``None``: a general policy without a lattice).
    where : str, optional
        The state for a person (its describing attributes, ``x 6, y 5, o 0``), filled in by
        :func:`verify_homomorphism`.

    Examples
    --------
    >>> print(Violation("C1", "open_door0", 12, "S3", "abstract action FORWARD but the policy takes TURN-LEFT"))
    C1 [policy open_door0, state 12, abstract state S3]: abstract action FORWARD but the policy takes TURN-LEFT
    """

    condition: str                 # "C1" .. "C5"
    policy: str | None
    state: int | None
    abstract: str | None
    detail: str
    amount: float | None = None
    node: str | None = None        # the lattice node checked (None: a general policy without a lattice)
    where: str | None = None       # the state for a person (x 6, y 5, o 0), "" where the detail says it

    def __str__(self) -> str:
        state = f"state {self.state}{f' ({self.where})' if self.where else ''}"
        where = ", ".join(x for x in (self.node and f"node {self.node}", self.policy and f"policy {self.policy}",
                                      self.state is not None and state,
                                      self.abstract and f"abstract state {self.abstract}") if x)
        return f"{self.condition} [{where}]: {self.detail}"


@dataclass
class VerificationReport:
    """Every violation found, the states checked, and rule precision (see the module docstring).

    Parameters
    ----------
    violations : list of Violation
    precision_correct, precision_total : int
        States where every rule that holds names one of the policy's actions, of those where
        some rule holds.
    checked_states : int
        States checked (mapped, and left out but covered by a rule), once for each lattice
        node that maps them.
    nodes : int
        The general policies checked: the lattice's nodes, or 1.
    epsilon : float
        The tolerance used.
    executed_correct, executed_total : int
        With a lattice: states of the base policies where the assembled lattice decides, and
        those where its action is one of the policy's (see the module docstring).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> rep = verify_homomorphism(load_reach_door_skill(), load_reach_door_policies())
    >>> rep.ok, rep.counts(), rep.rule_precision
    (True, {'C1': 0, 'C2': 0, 'C3': 0, 'C4': 0, 'C5': 0}, 1.0)
    """

    violations: list = field(default_factory=list)
    precision_correct: int = 0
    precision_total: int = 0
    checked_states: int = 0
    epsilon: float = 0.0
    nodes: int = 1
    executed_correct: int = 0
    executed_total: int = 0

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def execution_precision(self) -> float | None:
        """Of the base policies' states where the assembled lattice decides, the share where it takes one of their actions (``None``: no lattice)."""
        return self.executed_correct / self.executed_total if self.executed_total else None

    @property
    def rule_precision(self) -> float | None:
        return self.precision_correct / self.precision_total if self.precision_total else None

    def counts(self) -> dict:
        out = {c: 0 for c in ("C1", "C2", "C3", "C4", "C5")}
        for v in self.violations:
            out[v.condition] += 1
        return out

    def to_dict(self) -> dict:
        return {"ok": self.ok, "epsilon": self.epsilon, "checked_states": self.checked_states, "nodes": self.nodes,
                "violations": self.counts(), "rule_precision": self.rule_precision,
                "precision_counts": [self.precision_correct, self.precision_total],
                "execution_precision": self.execution_precision,
                "execution_counts": [self.executed_correct, self.executed_total],
                "details": [{"condition": v.condition, "node": v.node, "policy": v.policy, "state": v.state,
                             "abstract": v.abstract, "detail": v.detail, "amount": v.amount} for v in self.violations]}


def pair_policies(general: GeneralPolicy, bases: list) -> list:
    """The base policies in the order of ``general.mappings``, paired by name (or file SHA-256).

    A policy's name is its recorded ``policy_id`` (:func:`~polhom_logic.abstraction.prepare`),
    whatever its file is called; a mapping named after a file (skills that named policies so)
    pairs with the policy read from a file of that name or stem.

    Parameters
    ----------
    general : GeneralPolicy
    bases : list of BasePolicy

    Returns
    -------
    list of BasePolicy
        ``bases`` reordered to match ``general.mappings``.

    Raises
    ------
    ParameterError
        Naming every policy the skill maps that is missing and every policy given that the
        skill does not map.

    Examples
    --------
    >>> from polhom_logic.abstraction import prepare
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> [b.name for b in pair_policies(load_reach_door_skill(), prepare(load_reach_door_policies()[::-1]))]
    ['open_door0', 'open_door1']
    """
    by_name: dict = {}
    for b in bases:
        if b.name in by_name:
            raise ParameterError(f"policies: {b.name!r} is given twice")
        by_name[b.name] = b
    out, used, missing = [], set(), []
    for m in general.mappings:
        b = by_name.get(m.name)
        if b is None and m.sha256:
            b = next((x for x in bases if x.sha256 == m.sha256 and x.name not in used), None)
        if b is None:       # a skill written before policies were named by their policy_id: its file name
            b = next((x for x in bases if x.name not in used and x.file is not None
                      and m.name in (os.path.basename(x.file), Path(x.file).stem)), None)
        if b is None:
            missing.append(m.name)
            continue
        used.add(b.name)
        out.append(b)
    extra = [b.name for b in bases if b.name not in used]
    if missing or extra:
        parts = [f"the skill maps {', '.join(map(repr, missing))}, not given" if missing else "",
                 f"{', '.join(map(repr, extra))} {'is' if len(extra) == 1 else 'are'} not the skill's" if extra else ""]
        raise ParameterError(f"policies: expected the skill's {len(general.mappings)} base policies "
                             f"({', '.join(m.name for m in general.mappings)}); " + "; ".join(p for p in parts if p))
    return out


def verify_homomorphism(general: GeneralPolicy, policies, *, epsilon: float | None = None,
                        allow_unconverged: bool = False) -> VerificationReport:
    """Check C1–C5 for ``general`` (and every node of its lattice) against its base policies.

    Parameters
    ----------
    general : GeneralPolicy
    policies : list
        Policy graphs, files or prepared base policies: exactly the skill's, in any order.
    epsilon : float, optional
        The tolerance (default: the skill's own).
    allow_unconverged : bool
        A policy its learner recorded as not converged is refused unless this is set.

    Returns
    -------
    VerificationReport

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> rep = verify_homomorphism(load_reach_door_skill(), load_reach_door_policies()[::-1])
    >>> rep.ok, rep.counts()["C1"]
    (True, 0)

    References
    ----------
    Rajendran (2009), Chapter 4 (the conditions of a goal-based policy homomorphism) and Section 6.3.
    """
    eps = general.epsilon if epsilon is None else float(epsilon)
    if not 0 <= eps < 1:
        raise ParameterError(f"epsilon: expected a number in [0, 1), got {epsilon!r}")
    bases = pair_policies(general, prepare(policies))
    check_converged(bases, allow_unconverged)
    rep = VerificationReport(epsilon=eps)
    by_name = {b.name: b for b in bases}
    nodes = [TOP] + [n.id for n in general.levels]
    for nid in nodes:
        gp = general.node(nid) if general.levels else general
        _check(gp, [by_name[m.name] for m in gp.mappings], eps, rep, nid if general.levels else None)
    if general.levels:
        _check_executed(general, [by_name[m.name] for m in general.mappings], rep)
    rep.nodes = len(nodes) if general.levels else 1
    rep.violations = [v if v.where is not None or v.state is None or v.policy not in by_name
                      else replace(v, where=by_name[v.policy].where_text(v.state)) for v in rep.violations]
    return rep


def _check_executed(general: GeneralPolicy, bases: list, rep: VerificationReport) -> None:
    """C1 where the assembled lattice decides: the first non-goal rule that holds, in decision order."""
    owner = dict(zip((b.id for b in general.decision_states), general.decision_nodes))
    live = [x for x in general.decision_states if not x.is_goal]
    goal_id = general.goal.id
    for base, m in zip(bases, general.mappings):
        held = general.holds(base.observations)
        inv_g = m.inverse_g()
        H = np.column_stack([held[x.id] for x in live])
        first = np.where(H.any(axis=1), np.argmax(H, axis=1), -1)
        for s in range(base.n_states):
            if base.terminal[s] or base.goal[s] or held[goal_id][s] or first[s] < 0:
                continue
            b = live[first[s]]
            rep.executed_total += 1
            if any(a in base.actions[s] for a in inv_g.get(b.action, [])):
                rep.executed_correct += 1
                continue
            where = base.where_text(s)
            rep.violations.append(Violation(
                "C1", m.name, s, b.id, f"the lattice as options run it decides {b.action} here"
                f"{' (' + where + ')' if where else ''}, by node {owner[b.id]}'s rule, but the policy takes "
                f"{', '.join(sorted(base.actions[s])) or 'nothing'}", node=owner[b.id], where=""))


def _check(general: GeneralPolicy, bases: list, eps: float, rep: VerificationReport, node: str | None) -> None:
    def flag(*args, **kw):
        rep.violations.append(Violation(*args, **kw, node=node))

    by_id = {b.id: b for b in general.states}
    goal_id = general.goal.id
    # C4, abstract part: every non-goal abstract state reaches the goal under T'
    reach = {goal_id}
    preds: dict = {}
    for b in general.states:
        for b2, p in b.transitions.items():
            if p > 0:
                preds.setdefault(b2, set()).add(b.id)
    queue = deque([goal_id])
    while queue:
        x = queue.popleft()
        for y in preds.get(x, ()):
            if y not in reach:
                reach.add(y)
                queue.append(y)
    for b in general.states:
        if b.id not in reach:
            flag("C4", None, None, b.id, "does not reach the goal under the abstract transitions")

    order = [b.id for b in general.states]
    for base, m in zip(bases, general.mappings):
        held = general.holds(base.observations)
        H = np.column_stack([held[bid] for bid in order])
        n_held = H.sum(axis=1)                                          # how many rules hold, per state
        first = np.where(n_held > 0, np.argmax(H, axis=1), -1)         # the rule-based mapping
        inv_g = m.inverse_g()
        n = base.n_states
        for s, b in m.h.items():
            if not 0 <= s < n:
                flag("C4", m.name, s, b, f"state id {s} is not a state of the policy ({n} states)")
        for s in np.flatnonzero(base.goal):
            s = int(s)
            if m.h.get(s) != goal_id:
                flag("C4", m.name, s, m.h.get(s), "a goal state is not mapped to the abstract goal")

        def transitions(s, ab, block_of, how):
            acts = [a for a in inv_g.get(ab.action, []) if a in base.actions[s]]
            if not acts:
                flag("C1", m.name, s, ab.id, f"abstract action {ab.action} but the policy takes "
                     f"{', '.join(sorted(base.actions[s])) or 'nothing'}{how}")
                return
            mass: dict = {}
            out_mass = 0.0
            for s2, t in base.actions[s][acts[0]].items():
                b2 = block_of(s2)
                if b2 is None:
                    out_mass += t
                else:
                    mass[b2] = mass.get(b2, 0.0) + t
            if out_mass > eps + TOL:
                flag("C3", m.name, s, ab.id, f"{out_mass:.3g} of the probability leaves the covered part "
                     f"(allowed {eps:g}){how}", out_mass)
            for b2 in sorted(set(mass) | set(ab.transitions)):
                diff = abs(mass.get(b2, 0.0) - ab.transitions.get(b2, 0.0))
                if diff > eps + TOL:
                    flag("C2", m.name, s, ab.id, f"moves into {b2} with {mass.get(b2, 0.0):.3g}, "
                         f"the abstract transition says {ab.transitions.get(b2, 0.0):.3g}{how}", diff)

        for s, b in sorted(m.h.items()):
            if not 0 <= s < n:
                continue
            rep.checked_states += 1
            ab = by_id[b]
            # C5: own rule holds, no other rule holds
            if not held[b][s]:
                flag("C5", m.name, s, b, "the state does not satisfy its abstract state's rule")
            if n_held[s] > int(held[b][s]):
                others = [order[j] for j in np.flatnonzero(H[s]) if order[j] != b]
                flag("C5", m.name, s, b, f"the rules of {', '.join(others)} hold here too")
            if ab.is_goal:
                if not base.goal[s]:
                    flag("C4", m.name, s, b, "a non-goal state is mapped to the abstract goal")
                continue
            if base.goal[s] or base.terminal[s]:
                continue  # a goal state (reported above) or a boundary state: nothing to check
            transitions(s, ab, m.h.get, "")
        # the rule-based mapping on the states the stored mapping leaves out
        def by_rules(s2):
            return order[first[s2]] if first[s2] >= 0 else None

        for s in np.flatnonzero(first >= 0):
            s = int(s)
            if s in m.h:
                continue
            ab = general.states[first[s]]
            rep.checked_states += 1
            if ab.is_goal:
                if not base.goal[s]:
                    flag("C4", m.name, s, ab.id, "the goal's rule holds at a non-goal state the mapping leaves out "
                         "(an option would stop here)")
                continue
            if base.terminal[s]:
                continue
            transitions(s, ab, by_rules, " (at a state the mapping leaves out, where this rule holds)")
        # rule precision over every state of the policy
        deciding = [j for j, x in enumerate(general.states) if not x.is_goal]
        D = H[:, deciding]
        for s in np.flatnonzero(D.any(axis=1)):
            rep.precision_total += 1
            acts = [general.states[deciding[j]].action for j in np.flatnonzero(D[s])]
            ok = not base.terminal[s] and all(any(a in base.actions[s] for a in inv_g.get(act, [])) for act in acts)
            rep.precision_correct += int(ok)


def is_homomorphic(general: GeneralPolicy, policies, *, epsilon: float | None = None, allow_unconverged: bool = False) -> bool:
    """True when :func:`verify_homomorphism` finds no violation.

    Parameters
    ----------
    general : GeneralPolicy
    policies : list
        Exactly the skill's base policies, in any order.
    epsilon : float, optional
        Default: the skill's own.
    allow_unconverged : bool
        Check policies their learner recorded as not converged.

    Returns
    -------
    bool

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_lattice
    >>> is_homomorphic(load_reach_door_lattice(), load_reach_door_policies())
    True
    """
    return verify_homomorphism(general, policies, epsilon=epsilon, allow_unconverged=allow_unconverged).ok


def transfer_agreement(general: GeneralPolicy, policies) -> list[dict]:
    """Where a skill decides on policies it was not abstracted from, and how often it acts as they do.

    The verifier's conditions hold only on the skill's own base policies; on a policy of
    a new world (the same task, another map) this measures transfer: at each live state
    where the skill decides (as its options run it: the first rule that holds, the goal's
    excepted), whether its action is one the policy takes there. Actions are matched by
    name.

    Parameters
    ----------
    general : GeneralPolicy
    policies : list
        Policy graphs, files or prepared base policies, of any world with the skill's
        grammar's attributes.

    Returns
    -------
    list of dict
        Per policy: ``policy``, ``live_states``, ``decided`` (states where the skill
        decides), ``agree`` (where its action is one the policy takes), ``availability``
        (decided over live) and ``agreement`` (agree over decided; ``None`` if it decides nowhere).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_lattice, load_reach_door_policies
    >>> [(r["decided"] > 0, r["agreement"]) for r in transfer_agreement(load_reach_door_lattice(), load_reach_door_policies())]
    [(True, 1.0), (True, 1.0)]
    """
    out = []
    for base in prepare(policies):
        acts = general.actions(base.observations)
        live = [s for s in range(base.n_states) if not base.terminal[s] and not base.goal[s]]
        decided = [s for s in live if acts[s] is not None]
        agree = sum(1 for s in decided if acts[s] in base.actions[s])
        out.append({"policy": base.name, "live_states": len(live), "decided": len(decided), "agree": agree,
                    "availability": len(decided) / len(live) if live else None,
                    "agreement": agree / len(decided) if decided else None})
    return out
