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

Beside the violations it reports **rule precision**: of the base-policy states where
some non-goal rule holds (mapped or not), the share at which every such rule's action is
one of the policy's own actions there.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ParameterError
from .base import prepare
from .general import GeneralPolicy

__all__ = ["Violation", "VerificationReport", "verify_homomorphism", "is_homomorphic"]

TOL = 1e-9


@dataclass(frozen=True)
class Violation:
    condition: str                 # "C1" .. "C5"
    policy: str | None
    state: int | None
    abstract: str | None
    detail: str
    amount: float | None = None

    def __str__(self) -> str:
        where = ", ".join(x for x in (self.policy and f"policy {self.policy}",
                                      self.state is not None and f"state {self.state}",
                                      self.abstract and f"abstract state {self.abstract}") if x)
        return f"{self.condition} [{where}]: {self.detail}"


@dataclass
class VerificationReport:
    violations: list = field(default_factory=list)
    precision_correct: int = 0
    precision_total: int = 0
    checked_states: int = 0
    epsilon: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def rule_precision(self) -> float | None:
        return self.precision_correct / self.precision_total if self.precision_total else None

    def counts(self) -> dict:
        out = {c: 0 for c in ("C1", "C2", "C3", "C4", "C5")}
        for v in self.violations:
            out[v.condition] += 1
        return out

    def to_dict(self) -> dict:
        return {"ok": self.ok, "epsilon": self.epsilon, "checked_states": self.checked_states,
                "violations": self.counts(), "rule_precision": self.rule_precision,
                "precision_counts": [self.precision_correct, self.precision_total],
                "details": [{"condition": v.condition, "policy": v.policy, "state": v.state, "abstract": v.abstract,
                             "detail": v.detail, "amount": v.amount} for v in self.violations]}


def verify_homomorphism(general: GeneralPolicy, policies, *, epsilon: float | None = None) -> VerificationReport:
    """Check C1–C5 for ``general`` against ``policies`` (graphs, files or prepared base policies, in mapping order)."""
    eps = general.epsilon if epsilon is None else float(epsilon)
    if not 0 <= eps < 1:
        raise ParameterError(f"epsilon: expected a number in [0, 1), got {epsilon!r}")
    bases = prepare(policies)
    if len(bases) != len(general.mappings):
        raise ParameterError(f"policies: the general policy maps {len(general.mappings)} base policies, got {len(bases)}")
    rep = VerificationReport(epsilon=eps)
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
            rep.violations.append(Violation("C4", None, None, b.id, "does not reach the goal under the abstract transitions"))

    for base, m in zip(bases, general.mappings):
        held = general.holds(base.observations)
        inv_g: dict = {}
        for a, alpha in m.g.items():
            inv_g.setdefault(alpha, []).append(a)
        n = base.n_states
        for s, b in m.h.items():
            if not 0 <= s < n:
                rep.violations.append(Violation("C4", m.name, s, b, f"state id {s} is not a state of the policy ({n} states)"))
        for s in np.flatnonzero(base.goal):
            s = int(s)
            if m.h.get(s) != goal_id:
                rep.violations.append(Violation("C4", m.name, s, m.h.get(s), "a goal state is not mapped to the abstract goal"))
        for s, b in sorted(m.h.items()):
            if not 0 <= s < n:
                continue
            rep.checked_states += 1
            ab = by_id[b]
            # C5: own rule holds, no other rule holds
            if not held[b][s]:
                rep.violations.append(Violation("C5", m.name, s, b, "the state does not satisfy its abstract state's rule"))
            others = [x.id for x in general.states if x.id != b and held[x.id][s]]
            if others:
                rep.violations.append(Violation("C5", m.name, s, b, f"the rules of {', '.join(others)} hold here too"))
            if ab.is_goal:
                if not base.goal[s]:
                    rep.violations.append(Violation("C4", m.name, s, b, "a non-goal state is mapped to the abstract goal"))
                continue
            if base.goal[s]:
                continue  # reported above
            if base.terminal[s]:
                continue  # a boundary state: terminal, nothing to check
            acts = [a for a in inv_g.get(ab.action, []) if a in base.actions[s]]
            if not acts:
                rep.violations.append(Violation("C1", m.name, s, b, f"abstract action {ab.action} but the policy takes "
                                                f"{', '.join(sorted(base.actions[s])) or 'nothing'}"))
                continue
            outs = base.actions[s][acts[0]]
            mass: dict = {}
            out_mass = 0.0
            for s2, t in outs.items():
                b2 = m.h.get(s2)
                if b2 is None:
                    out_mass += t
                else:
                    mass[b2] = mass.get(b2, 0.0) + t
            if out_mass > eps + TOL:
                rep.violations.append(Violation("C3", m.name, s, b, f"{out_mass:.3g} of the probability leaves the covered part "
                                                f"(allowed {eps:g})", out_mass))
            for b2 in sorted(set(mass) | set(ab.transitions)):
                diff = abs(mass.get(b2, 0.0) - ab.transitions.get(b2, 0.0))
                if diff > eps + TOL:
                    rep.violations.append(Violation("C2", m.name, s, b, f"moves into {b2} with {mass.get(b2, 0.0):.3g}, "
                                                    f"the abstract transition says {ab.transitions.get(b2, 0.0):.3g}", diff))
        # rule precision over every state of the policy
        acts_of = {x.id: x.action for x in general.states if not x.is_goal}
        for s in range(n):
            holding = [bid for bid in acts_of if held[bid][s]]
            if not holding:
                continue
            rep.precision_total += 1
            ok = not base.terminal[s] and all(any(a in base.actions[s] for a in inv_g.get(acts_of[bid], [])) for bid in holding)
            rep.precision_correct += int(ok)
    return rep


def is_homomorphic(general: GeneralPolicy, policies, *, epsilon: float | None = None) -> bool:
    """True when :func:`verify_homomorphism` finds no violation."""
    return verify_homomorphism(general, policies, epsilon=epsilon).ok
