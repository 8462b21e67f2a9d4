"""A brute-force oracle for the abstraction search, for tiny deterministic worlds.

It knows nothing of python-constraint, the rule inducer or the search's order: it tries
every extension — one group ``(action, successor block)`` per policy — in every order
(depth-first, memoised on the partition), accepts an extension when a single conjunction
of interval and boolean literals separates its states from all others (the bounding box
of the positives excludes every other state: exact for conjunctions), and returns the
largest coverage reachable.
"""

from __future__ import annotations


import numpy as np


def _groups(bases, h):
    out = []
    for i, b in enumerate(bases):
        g: dict = {}
        for s in range(b.n_states):
            if s in h[i] or b.terminal[s]:
                continue
            for a, outs in b.actions[s].items():
                blocks = {h[i].get(s2) for s2 in outs}
                if None in blocks or len(blocks) != 1:
                    continue
                g.setdefault((a, blocks.pop()), []).append(s)
        out.append(g)
    return out


def _separable(X, pos, kinds):
    P = X[pos]
    ok = np.ones(len(X), dtype=bool)
    for j, kind in enumerate(kinds):
        lo, hi = P[:, j].min(), P[:, j].max()
        ok &= (X[:, j] >= lo) & (X[:, j] <= hi)
    return not (ok & ~pos).any()


def extensions(bases, X, offsets, kinds, h):
    """Every feasible extension from mapping ``h``: a tuple of (policy, states) per policy."""
    groups = _groups(bases, h)
    keys = set.intersection(*[set(g) for g in groups]) if groups else set()
    out = []
    for key in sorted(keys, key=str):
        pos = np.zeros(len(X), dtype=bool)
        for i, g in enumerate(groups):
            pos[offsets[i] + np.asarray(g[key])] = True
        if _separable(X, pos, kinds):
            out.append((key, [g[key] for g in groups]))
    return out


def max_coverage(bases, X, offsets, kinds, h0):
    """The largest number of mapped states reachable from ``h0`` by any sequence of extensions."""
    memo: dict = {}

    def canon(h):
        blocks: dict = {}
        for i, hi in enumerate(h):
            for s, b in hi.items():
                blocks.setdefault(b, set()).add((i, s))
        return frozenset(frozenset(v) for v in blocks.values())

    def dfs(h, next_id):
        key = canon(h)
        if key in memo:
            return memo[key]
        best = sum(len(x) for x in h)
        for _, states in extensions(bases, X, offsets, kinds, h):
            h2 = [dict(x) for x in h]
            for i, ss in enumerate(states):
                for s in ss:
                    h2[i][s] = next_id
            best = max(best, dfs(h2, next_id + 1))
        memo[key] = best
        return best

    return dfs([dict(x) for x in h0], 10_000)
