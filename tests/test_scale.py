"""The search at scale (issue 34): the maximal policy subsets are found without enumerating subsets."""

from __future__ import annotations

from itertools import combinations
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

import polhom_logic.abstraction.search as search
from polhom_logic.abstraction.search import EXACT_SUPPORT, _maximal_subsets, _supports
from polhom_logic.experiments.common import learn_policies
from polhom_logic.experiments.reuse import reach_door_specs
from polhom_logic.experiments.task_types import task_type_specs


def enumerate_every_subset(st, in_play, groups, max_solutions, max_evaluations, scorer):
    """The readable reference: every subset of the policies in play, largest first (exponential)."""
    found = []
    for size in range(len(in_play) - 1, 0, -1):
        for sub in combinations(in_play, size):
            if any(set(sub) <= set(f) for f in found):
                continue
            if st.best(list(sub), groups, max_solutions, max_evaluations, scorer).best is not None:
                found.append(sub)
    return [list(f) for f in found]


class Planted:
    """A search state whose extensions are planted: a subset extends iff it lies in one of ``passing``."""

    eps = 0.0

    def __init__(self, passing):
        self.passing = [set(p) for p in passing]
        self.calls = 0

    def best(self, sub, groups, max_solutions, max_evaluations, scorer):
        self.calls += 1
        ok = any(set(sub) <= p for p in self.passing)
        return SimpleNamespace(best=object() if ok else None)


def planted_case(n, families, passing_picks):
    """Policies 0..n-1; group ``j`` is held by the policies of ``families[j]``; what extends is inside a family."""
    groups = [{("F", j): [0] for j, fam in enumerate(families) if i in fam} for i in range(n)]
    passing = []
    for j, pick in passing_picks:               # a passing set is part of a family (a rule may fail for the rest)
        fam = sorted(families[j % len(families)])
        passing.append([p for k, p in enumerate(fam) if pick >> k & 1])
    return Planted(passing), groups


@settings(max_examples=150, deadline=None)
@given(hs.integers(2, 9).flatmap(lambda n: hs.tuples(
    hs.just(n),
    hs.lists(hs.sets(hs.integers(0, n - 1), min_size=1), min_size=1, max_size=5),
    hs.lists(hs.tuples(hs.integers(0, 10), hs.integers(0, 2 ** n - 1)), max_size=6))))
def test_maximal_subsets_equal_the_enumeration_of_every_subset(case):
    n, families, picks = case
    st, groups = planted_case(n, families, picks)
    in_play = list(range(n))
    expected = enumerate_every_subset(st, in_play, groups, 0, 0, None)
    st_new, _ = planted_case(n, families, picks)
    assert _maximal_subsets(st_new, in_play, groups, 0, 0, None) == expected


def test_maximal_subsets_of_forty_similar_policies_take_a_few_searches_not_two_to_the_forty():
    # issue 34: 40 policies spent over 594 s here; one support of 39 and one of 37 need two searches
    n = 40
    families = [set(range(39)), set(range(37)) | {39}]
    st, groups = planted_case(n, families, [(0, 2 ** 39 - 1), (1, 2 ** 38 - 1)])
    assert _maximal_subsets(st, list(range(n)), groups, 0, 0, None) == [list(range(39)), list(range(37)) + [39]]
    assert st.calls <= 3
    # a support larger than EXACT_SUPPORT with no extension of its own: one maximal subset, grown greedily
    big = set(range(EXACT_SUPPORT + 5))
    st, groups = planted_case(len(big), [big], [(0, 2 ** (len(big) - 2) - 1)])
    got = _maximal_subsets(st, sorted(big), groups, 0, 0, None)
    assert got == [list(range(len(big) - 2))] and st.calls <= len(big) + 1


def test_supports_at_epsilon_are_the_policy_sets_of_maximal_compatible_choices():
    st = SimpleNamespace(eps=0.2, compatible=lambda a, b: a[0] == b[0] and abs(a[1] - b[1]) <= 0.2)
    groups = [{("F", 0.0): [1], ("L", 0.5): [2]}, {("F", 0.15): [3]}, {("F", 0.3): [4], ("L", 0.6): [5]}]
    assert _supports(st, [0, 1, 2], groups) == [(0, 1), (0, 2), (1, 2)]      # F: 0~1, 1~2, not 0~2; L: 0~2


@pytest.mark.parametrize("which", ["E4", "E5", "E1"])
def test_the_thesis_cases_give_the_same_maximal_subsets_as_the_enumeration(which, monkeypatch):
    from polhom_logic.abstraction import abstract_policies
    stochastic = which == "E5"
    specs = task_type_specs(stochastic) if which in ("E4", "E5") else reach_door_specs(stochastic)
    graphs, _ = learn_policies(specs, seed=0, source="optimal")
    seen = []
    new = search._maximal_subsets

    def both(*args):
        got = new(*args)
        seen.append((got, enumerate_every_subset(*args)))
        return got
    monkeypatch.setattr(search, "_maximal_subsets", both)
    abstract_policies(graphs, epsilon=0.2 if stochastic else 0.0, seed=0)
    assert seen and all(got == expected for got, expected in seen)


def test_a_lattice_searched_in_two_processes_is_the_lattice_searched_in_one():
    # issue 34: the lattice's node searches of one level run in worker processes; each continues from its parent
    # alone, so the skill is the same to the byte
    import json
    from polhom_logic.abstraction import skill_to_json
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.exceptions import ParameterError
    from polhom_logic.utility import abstract_lattice
    one = abstract_lattice(load_reach_door_policies(), max_states=12, seed=0)
    two = abstract_lattice(load_reach_door_policies(), max_states=12, seed=0, jobs=2)
    assert len(one.searches) == 3
    assert json.dumps(skill_to_json(one.general), sort_keys=True) == json.dumps(skill_to_json(two.general), sort_keys=True)
    assert one.dropped == two.dropped and one.gains == two.gains
    # the pool's idle workers held the caller's pipes for minutes: a concurrent.futures worker that built a lattice
    # with jobs=2 returned its result, then could not end. None is left behind
    from joblib.externals.loky import reusable_executor
    pool = reusable_executor._executor
    assert pool is None or not any(p.is_alive() for p in (pool._processes or {}).values())
    with pytest.raises(ParameterError, match=r"^jobs: expected a positive whole number of processes, got 0$"):
        abstract_lattice(load_reach_door_policies(), max_states=3, jobs=0)


def _frontier(st) -> tuple:
    """A search state's frontier, in a form two states can be compared by."""
    return ([dict(h) for h in st.h], [{k: sorted(v) for k, v in g.items()} for g in st.groups],
            [dict(k) for k in st.key_of], [{k: dict(v) for k, v in m.items()} for m in st.mass],
            {k: sorted(v) for k, v in st._holders.items()})


@pytest.mark.parametrize("keep", [0, 3])
def test_truncating_a_search_state_is_mapping_its_kept_states_anew(keep):
    """_State.truncate rebuilds only the policies with an undone state (a lattice's single-policy search undoes steps of
    one policy among many); the frontier it leaves is the one mapping every kept state again from nothing gives."""
    from polhom_logic.abstraction import abstract_policies, continue_search
    from polhom_logic.datasets import load_reach_door_policies
    top = abstract_policies(load_reach_door_policies(), max_states=4)
    one = continue_search(top, ["open_door0"], max_states=12, report_subsets=False)
    n = len(top.general.states) + keep
    assert len(one._state.states) > n
    got = one._state.fork()
    got.truncate(n)
    ref = one._state.fork()                          # the reference: every policy's frontier rebuilt from nothing
    gone = {b.id for b in ref.states[n:]}
    ref.states = ref.states[:n]
    old, ref.h = ref.h, [dict() for _ in ref.h]
    ref._reset_frontier()
    for i, h in enumerate(old):
        for s, b in h.items():
            if b not in gone:
                ref.map(i, s, b)
    assert _frontier(got) == _frontier(ref)
    assert [b.id for b in got.states] == [b.id for b in ref.states] and set(got.rules) == set(ref.rules) - gone
    assert got._common_groups(one.in_play) == ref._common_groups(one.in_play)
