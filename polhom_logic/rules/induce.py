"""Finding rules by decision-tree induction (scikit-learn), following the estimator contract.

:class:`RuleInducer` trains a ``DecisionTreeClassifier`` on positive and negative
states, walks the fitted ``tree_`` arrays (it never parses ``export_text``) and turns
every leaf that holds only positives into a conjunction of the literals on its path.
Literals not needed to keep every negative out are pruned greedily (keeping the most
positives), and the result is simplified (intervals, integer bounds, implied literals).

``rule_`` is one conjunction for the positives: a pruned leaf conjunction that covers
them all when the tree has one, otherwise the pruned bounding box of the positives
(the most specific conjunction over the features, which excludes every negative exactly
when any conjunction does). ``consistent_`` tells whether ``rule_`` covers every
positive and no negative.

Examples
--------
>>> import numpy as np
>>> X = np.array([[2, 5, 0], [2, 5, 0], [1, 5, 0], [2, 4, 0], [2, 5, 1], [3, 6, 0]], dtype=float)
>>> y = np.array([1, 1, 0, 0, 0, 0], dtype=bool)
>>> ind = RuleInducer(random_state=0).fit(X, y, feature_names=["DTF", "ADFG", "ALHG"],
...                                       feature_kinds=["number", "number", "boolean"])
>>> str(ind.rule_), ind.consistent_
('ADFG = 5 ∧ ¬ALHG ∧ DTF ≥ 2', True)

Pruning kept ``DTF ≥ 2`` rather than ``DTF = 2``: no negative has ``DTF > 2`` with
``ADFG = 5``, so the more general literal is enough.
"""

from __future__ import annotations

import threading

import numpy as np
import sklearn
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils import check_random_state
from sklearn.utils.multiclass import type_of_target
from sklearn.utils.validation import check_is_fitted, validate_data

from ..exceptions import NotFittedError, RuleError
from ..kernels.rules import any_in_box, prune_literals
from ..kernels.tree import RAND_R_MAX, dense_ranks, grow_tree
from .compiled import literal_arrays
from .model import Conjunction, Literal, Rule
from .simplify import simplify_conjunction

__all__ = ["RuleInducer"]


class RuleInducer(ClassifierMixin, BaseEstimator):
    """Induce conjunctive rules separating positive from negative states (a scikit-learn binary classifier).

    The labels are two classes: the positive states are the greater class (``True``, 1,
    or the second in sorted order); ``predict`` says where ``rule_`` holds. It passes
    scikit-learn's ``check_estimator``; it declares itself binary-only through its tags
    (a rule separates one set of states from the rest; several actions are several
    inducers, as :func:`polhom_logic.rules.action_rules` does).

    Parameters
    ----------
    max_depth : int or None
        Depth bound of the decision tree (``None``: grow until leaves are pure).
    min_samples_leaf : int, default 1
    criterion : {"gini", "entropy", "log_loss"}, default "gini"
    prune : bool, default True
        Drop literals that are not needed to exclude the negatives.
    random_state : int, default 0
        Seeds the tree (ties between equally good splits).
    builder : {"compiled", "sklearn"}, default "compiled"
        Who grows the tree: the compiled builder (:func:`polhom_logic.kernels.grow_tree`,
        scikit-learn's best-split tree node for node, some ten times faster on the
        search's small samples) or scikit-learn's ``DecisionTreeClassifier`` itself. Both
        give the same tree, hence the same rules.

    Attributes
    ----------
    estimator_ : DecisionTreeClassifier or None
        The fitted scikit-learn tree with ``builder="sklearn"``; ``None`` with the compiled
        builder, or when every state is positive (no tree is grown).
    raw_rules_ : list of Rule
        The path conjunction of every pure-positive leaf, as the tree has it.
    rules_ : list of Rule
        Those conjunctions pruned and simplified, most positives first.
    rule_ : Rule
        One conjunction for all positives (see the module docstring).
    consistent_ : bool
    feature_names_ : ndarray of str
        The names the rules use for the columns (``feature_names``, the features' names,
        or ``x0, x1, ...``); ``feature_names_in_`` is set, as scikit-learn does, only when
        ``X`` is a DataFrame.
    classes_ : ndarray
        The two classes (negative, positive).
    n_features_in_ : int

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0], [1.0], [2.0], [3.0]])
    >>> ind = RuleInducer().fit(X, np.array([True, True, False, False]), feature_names=["DTF"])
    >>> str(ind.rule_), ind.predict(X).tolist()
    ('DTF ≤ 1', [True, True, False, False])
    """

    def __init__(self, *, max_depth: int | None = None, min_samples_leaf: int = 1, criterion: str = "gini",
                 prune: bool = True, random_state: int | None = 0, builder: str = "compiled"):
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.criterion = criterion
        self.prune = prune
        self.random_state = random_state
        self.builder = builder

    # ---------------------------------------------------------------- fit
    @staticmethod
    def prepare(X, whole: tuple | None = None, rows=None) -> tuple:
        """``X`` as the tree reads it, which columns hold integers only, and the columns' ranks, for :meth:`fit`'s ``prepared``.

        With ``whole`` (``prepare`` of a larger matrix) and ``rows`` (the rows of it that
        ``X`` is), the conversion and the ranks are cut from ``whole``: a caller that fits
        many row samples of one matrix prepares it once.
        """
        X = np.asarray(X, dtype=np.float64)
        if whole is None:
            X32 = np.ascontiguousarray(X, dtype=np.float32)
            return (X32, np.all(X == np.round(X), axis=0)) + tuple(dense_ranks(X32))
        if rows is None or len(whole) != 5:
            raise RuleError("whole, rows: expected RuleInducer.prepare of the larger matrix and the rows of it that X is")
        W32, integer, rank, value, n_values = whole
        integer = integer.copy()
        other = np.flatnonzero(~integer)      # a column of integers on every row is one on these rows
        if len(other):
            sub = X[:, other]
            integer[other] = np.all(sub == np.round(sub), axis=0)
        return W32[rows], integer, rank[rows], value, n_values

    def fit(self, X, y, *, feature_names=None, feature_kinds=None, features=None, check_input: bool = True,
            prepared: tuple | None = None) -> "RuleInducer":
        """Fit on feature matrix ``X`` (n_states, n_features) and the labels ``y`` of two classes.

        Name the columns with ``feature_names`` (and ``feature_kinds``: ``"number"`` or
        ``"boolean"`` per column), or pass the :class:`~polhom_logic.features.Feature`
        objects of a fitted ``FeatureSpace`` as ``features``. ``check_input=False`` skips
        scikit-learn's input validation, for callers that pass a finite float64 matrix
        and boolean labels with at least one positive (the abstraction search does, some
        ten thousand times per large world: the validation cost as much as the tree).
        ``prepared``, with ``check_input=False``, is :meth:`prepare` of this same ``X``, for
        a caller that fits one matrix against many label sets.
        """
        if prepared is not None and check_input:
            raise RuleError("prepared: only with check_input=False (it skips the checks it was made after)")
        if not check_input:
            X, y = np.asarray(X, dtype=np.float64), np.asarray(y, dtype=bool)
            if X.ndim != 2 or y.shape != (X.shape[0],) or not y.any():
                raise RuleError(f"X, y: check_input=False needs a 2-D matrix and boolean labels with a positive, "
                                f"got shapes {X.shape}, {y.shape}")
            self.n_features_in_ = X.shape[1]
            self.classes_ = np.array([False, True])
            if prepared is not None and (len(prepared) != 5 or prepared[0].shape != X.shape
                                         or prepared[1].shape != (X.shape[1],) or prepared[2].shape != X.shape):
                raise RuleError(f"prepared: expected RuleInducer.prepare of X (shape {X.shape}), got shape {prepared[0].shape}")
            return self._fit(X, y, feature_names, feature_kinds, features, prepared)
        if not hasattr(X, "tocsr") and y is not None:   # the usual faults, in our words; the rest in scikit-learn's
            Xa, ya = np.asarray(X), np.asarray(y)
            if Xa.ndim == 2 and Xa.dtype.kind in "fiub":
                if ya.shape not in ((Xa.shape[0],), (Xa.shape[0], 1)):
                    raise RuleError(f"y: expected {Xa.shape[0]} labels (one per row of X), got shape {ya.shape}")
                if not np.all(np.isfinite(Xa)):
                    raise RuleError("X: contains NaN or infinite values")
        try:
            X, y = validate_data(self, X, y, dtype=np.float64, ensure_min_samples=1)
        except ValueError as exc:
            raise RuleError(f"X, y: {' '.join(str(exc).split())}") from None
        try:
            y_type = type_of_target(y, input_name="y", raise_unknown=True)
        except ValueError as exc:
            raise RuleError(f"y: {' '.join(str(exc).split())}") from None
        if y_type.startswith("continuous"):
            raise RuleError(f"y: Unknown label type: {y_type} (expected the labels of positive and negative states)")
        if y_type not in ("binary", "unknown") and len(np.unique(y)) > 1:
            raise RuleError(f"y: Only binary classification is supported (positive and negative states). "
                            f"The type of the target is {y_type}.")
        classes = np.unique(y)
        if len(classes) == 1 and not (classes[0] is True or classes[0] == 1 or classes[0] is np.True_):
            raise RuleError("y: no positive state to find a rule for (only one class)")
        self.classes_ = classes if len(classes) == 2 else np.array([False, classes[0]], dtype=object if classes.dtype == object else None)
        return self._fit(X, y == self.classes_[-1], feature_names, feature_kinds, features)

    def _fit(self, X, y, feature_names, feature_kinds, features, prepared=None) -> "RuleInducer":
        if self.max_depth is not None and (not isinstance(self.max_depth, int) or self.max_depth < 1):
            raise RuleError(f"max_depth: expected a positive int or None, got {self.max_depth!r}")
        msl = self.min_samples_leaf
        if isinstance(msl, bool) or not (isinstance(msl, (int, np.integer)) and msl >= 1
                                         or isinstance(msl, float) and 0.0 < msl < 1.0):
            raise RuleError(f"min_samples_leaf: expected an int >= 1 or a float in (0, 1), got {msl!r}")
        if self.criterion not in ("gini", "entropy", "log_loss"):
            raise RuleError(f"criterion: expected 'gini', 'entropy' or 'log_loss', got {self.criterion!r}")
        if self.builder not in ("compiled", "sklearn"):
            raise RuleError(f"builder: expected 'compiled' or 'sklearn', got {self.builder!r}")
        if features is not None:
            feature_names = [f.name for f in features]
            feature_kinds = [f.kind for f in features]
        if feature_names is None:
            feature_names = [f"x{j}" for j in range(X.shape[1])]
        if len(feature_names) != X.shape[1] or len(set(feature_names)) != len(feature_names):
            raise RuleError(f"feature_names: expected {X.shape[1]} distinct names, got {len(feature_names)}")
        kinds = list(feature_kinds) if feature_kinds is not None else ["number"] * X.shape[1]
        if len(kinds) != X.shape[1] or any(k not in ("number", "boolean") for k in kinds):
            raise RuleError(f"feature_kinds: expected {X.shape[1]} entries, each 'number' or 'boolean'")
        if prepared is None and self.builder == "compiled" and not y.all():
            prepared = self.prepare(X)       # the tree's input and the integer columns, found once
        integer = np.all(X == np.round(X), axis=0) if prepared is None else prepared[1]
        self.feature_names_ = np.asarray(feature_names, dtype=object)
        self._names, self._kinds, self._integer = list(feature_names), kinds, integer
        cols = {name: j for j, name in enumerate(feature_names)}   # built once: every rule below reads it

        if y.all():
            raw = [Rule.conjunction(())]
            self.estimator_ = None
        else:
            raw = [Rule.conjunction(lits) for lits in self._leaf_paths(*self._grow(X, y, prepared))]
        self.raw_rules_ = raw
        pos, neg = y, ~y
        rules = []
        for r in raw:
            lits = list(r.literals)
            if self.prune:
                lits = _prune(lits, X, cols, pos, neg)
            simple = simplify_conjunction(Conjunction(tuple(lits)), training=(X, cols))
            if simple is not None:
                cand = Rule((simple,))
                if cand not in rules:
                    rules.append(cand)
        held = {id(r): r.evaluate(X, cols) for r in rules}
        cover = {id(r): int(np.count_nonzero(held[id(r)] & pos)) for r in rules}
        rules.sort(key=lambda r: (-cover[id(r)], len(r.literals)))
        self.rules_ = rules
        n_pos = int(np.count_nonzero(pos))
        best = next((r for r in rules if cover[id(r)] == n_pos and not (held[id(r)] & neg).any()), None)
        if best is None:
            best = self._bounding_box(X, cols, pos, neg)
        if best is None:
            best = rules[0] if rules else Rule.conjunction(())
        self.rule_ = best
        sat = held[id(best)] if id(best) in held else best.evaluate(X, cols)
        self.consistent_ = bool(sat[pos].all() and not sat[neg].any())
        return self

    def _literal(self, j: int, op: str, thr: float) -> Literal:
        name = self.feature_names_[j]
        if self._kinds[j] == "boolean":
            return Literal(name, "is", op == ">")
        return Literal(name, op, float(thr), bool(self._integer[j]))

    def _grow(self, X, y, prepared) -> tuple:
        """The tree's children, split features and thresholds (lists) and which nodes hold positives only."""
        if self.builder == "sklearn":
            tree = DecisionTreeClassifier(max_depth=self.max_depth, min_samples_leaf=self.min_samples_leaf,
                                          criterion=self.criterion, random_state=_seeded(self.random_state))
            # the tree's own layout and dtype, checked above (finite, 2-D, labels): sklearn's own input and
            # parameter checks are skipped, as they cost more than the fit on the search's small samples
            with sklearn.config_context(skip_parameter_validation=True):
                tree.fit(np.asfortranarray(X if prepared is None else prepared[0], dtype=np.float32), y, check_input=False)
            self.estimator_ = tree
            t = tree.tree_
            value = t.value[:, 0, :]
            pos_col = list(tree.classes_).index(True)
            pure = (value[:, pos_col] > 0) & (value[:, 1 - pos_col] == 0)
            return t.children_left.tolist(), t.children_right.tolist(), t.feature.tolist(), t.threshold.tolist(), pure.tolist()
        self.estimator_ = None
        X32, _, rank, value, n_values = prepared      # _fit prepares X where the caller did not
        msl = self.min_samples_leaf
        msl = int(np.ceil(msl * len(y))) if isinstance(msl, float) else int(msl)
        # the one draw scikit-learn's splitter makes from the estimator's generator
        seed = check_random_state(_seeded(self.random_state)).randint(0, RAND_R_MAX)
        left, right, feature, threshold, count = grow_tree(
            X32, y, rank, value, n_values, np.iinfo(np.int32).max if self.max_depth is None else self.max_depth,
            msl, self.criterion != "gini", seed)
        pure = (count[:, 1] > 0) & (count[:, 0] == 0)
        return left.tolist(), right.tolist(), feature.tolist(), threshold.tolist(), pure.tolist()

    def _leaf_paths(self, lefts, rights, feats, thrs, pure) -> list[list[Literal]]:
        out = []
        stack = [(0, [])]
        while stack:
            node, path = stack.pop()
            left, right = lefts[node], rights[node]
            if left == -1:
                if pure[node]:
                    out.append(path)
                continue
            j, thr = feats[node], thrs[node]
            stack.append((right, path + [self._literal(j, ">", thr)]))
            stack.append((left, path + [self._literal(j, "<=", thr)]))
        return out

    def _bounding_box(self, X, cols, pos, neg) -> Rule | None:
        """The most specific conjunction over all features that covers the positives, pruned; ``None`` if a negative fits in it."""
        P = X[pos]
        los, his = P.min(axis=0), P.max(axis=0)
        # does a negative lie in the box? (what the box's literals below say; compiled, each negative checked until
        # it leaves the box)
        boolean = np.array([k == "boolean" for k in self._kinds], dtype=bool)
        num = np.flatnonzero(~boolean)
        fixed = np.flatnonzero(boolean & (los == his))    # a boolean feature bounds the box only where the positives agree
        if any_in_box(np.ascontiguousarray(X, dtype=np.float64), np.flatnonzero(neg), num, los[num], his[num], fixed,
                      los[fixed] > 0.5):
            return None
        lits = []
        for j, name in enumerate(cols):
            lo, hi = los[j], his[j]
            if self._kinds[j] == "boolean":
                if lo == hi:
                    lits.append(Literal(name, "is", bool(lo > 0.5)))
                continue
            integer = bool(self._integer[j])
            if lo == hi:
                lits.append(Literal(name, "==", float(lo), integer))
            else:
                lits += [Literal(name, ">=", float(lo), integer), Literal(name, "<=", float(hi), integer)]
        if self.prune:
            lits = _prune(lits, X, cols, pos, neg)
        simple = simplify_conjunction(Conjunction(tuple(lits)), training=(X, cols))
        return Rule((simple,)) if simple is not None else None

    # ---------------------------------------------------------------- use
    def _check_fitted(self):
        try:
            check_is_fitted(self, "rule_")
        except sklearn.exceptions.NotFittedError:
            raise NotFittedError("this RuleInducer is not fitted yet: call fit(X, y, ...) first") from None

    def predict(self, X) -> np.ndarray:
        """The positive class where ``rule_`` holds, the negative one elsewhere."""
        self._check_fitted()
        try:
            X = validate_data(self, X, dtype=np.float64, reset=False)
        except ValueError as exc:
            raise RuleError(f"X: {' '.join(str(exc).split())}") from None
        held = self.rule_.evaluate(X, list(self._names))
        return self.classes_[held.astype(int)] if len(self.classes_) == 2 else np.full(len(X), self.classes_[-1])

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False      # a rule separates one class of states from the rest
        return tags


def _prune(lits: list[Literal], X: np.ndarray, cols, pos: np.ndarray, neg: np.ndarray) -> list[Literal]:
    """Greedily drop literals while no negative satisfies the conjunction, keeping the most positives.

    Each round drops, among the literals whose removal lets no negative in, the one that lets
    the most positives in (ties: the later, deeper literal); compiled
    (:func:`~polhom_logic.kernels.prune_literals`), as rule induction runs it on every leaf of
    every tree.
    """
    if not lits:
        return lits
    keep = prune_literals(np.asarray(X, dtype=np.float64), *literal_arrays(lits, cols), pos, neg)
    return [lit for lit, k in zip(lits, keep) if k]


_RANDOM = threading.local()


def _seeded(seed):
    """A RandomState seeded with ``seed``, the one the tree would build from it (``None`` and instances pass through).

    Seeding an existing generator costs microseconds where building one costs a quarter of
    a millisecond, as much as fitting a small tree; one generator per thread is reused.
    """
    if seed is None or isinstance(seed, np.random.RandomState):
        return seed
    rs = getattr(_RANDOM, "rs", None)
    if rs is None:
        rs = _RANDOM.rs = np.random.RandomState(seed)
    rs.seed(seed)
    return rs
