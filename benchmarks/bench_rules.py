"""Benchmark: simplifying a 10-literal rule, and inducing one rule from 5,000 states x 100 features.

Prints the figures and writes ``benchmarks/results/rules.json``. Targets (issue 4):
simplifying a 10-literal rule <= 5 ms (warm); inducing one rule from 5,000 states x 100
features <= 20 ms. Not a test: targets are reported beside the figures, never asserted.

    python benchmarks/bench_rules.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.rules import Literal, Rule, RuleInducer, simplify_rule


def ten_literal_rule() -> Rule:
    return Rule.conjunction([
        Literal("DTF", ">", 1.5, True), Literal("DTF", "<=", 2.5, True), Literal("ADFG", ">", 4.5, True),
        Literal("ADFG", "<=", 5.5, True), Literal("ALHG", "is", False), Literal("DTR", ">", -0.5, True),
        Literal("DTR", "<=", 6.5, True), Literal("DTF", ">", 0.5, True), Literal("BF", "is", False),
        Literal("ADFG", "<=", 9.5, True)])


def induction_data(seed: int = 0):
    """5,000 states x 100 integer/boolean features; positives are a hidden three-literal conjunction."""
    rng = np.random.default_rng(seed)
    n, k = 5000, 100
    X = np.empty((n, k))
    kinds = []
    for j in range(k):
        if j % 3 == 2:
            X[:, j] = rng.integers(0, 2, n)
            kinds.append("boolean")
        else:
            X[:, j] = rng.integers(-8, 9, n)
            kinds.append("number")
    y = (X[:, 0] == 2) & (X[:, 1] <= 3) & (X[:, 2] == 0)
    return X, y, [f"f{j}" for j in range(k)], kinds


def main() -> dict:
    r = ten_literal_rule()
    simplify_rule(r)  # warm
    reps = 2000
    tic = time.perf_counter()
    for _ in range(reps):
        simple = simplify_rule(r)
    simplify_ms = (time.perf_counter() - tic) / reps * 1000
    X, y, names, kinds = induction_data()
    RuleInducer().fit(X, y, feature_names=names, feature_kinds=kinds)  # warm
    times = []
    for _ in range(10):
        tic = time.perf_counter()
        ind = RuleInducer().fit(X, y, feature_names=names, feature_kinds=kinds)
        times.append(time.perf_counter() - tic)
    induce_ms = float(np.median(times)) * 1000
    result = {
        "simplify_10_literals_ms": round(simplify_ms, 4), "simplified": str(simple),
        "induce_5000x100_ms_median": round(induce_ms, 2), "induce_ms_all": [round(t * 1000, 2) for t in times],
        "induced": str(ind.rule_), "consistent": ind.consistent_,
        "targets": {"simplify_ms": 5.0, "induce_ms": 20.0},
        "met": {"simplify": simplify_ms <= 5.0, "induce": induce_ms <= 20.0},
    }
    print(f"simplify a 10-literal rule: {simplify_ms:.3f} ms  (target 5 ms) -> {simple}")
    print(f"induce one rule, 5,000 states x 100 features: median {induce_ms:.1f} ms of 10  (target 20 ms) -> {ind.rule_}")
    out = Path(__file__).parent / "results" / "rules.json"
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
