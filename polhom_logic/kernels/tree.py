"""A compiled decision-tree builder: scikit-learn's best-split, depth-first tree, bit for bit.

Rule induction fits a small tree for every candidate abstract state, thousands of times
per lattice, on a few hundred to a few thousand states; scikit-learn's tree spends as long
in its Python set-up per call as in the Cython build. :func:`grow_tree` builds the tree
``DecisionTreeClassifier(criterion=..., max_depth=..., min_samples_leaf=...,
random_state=...)`` builds on dense ``float32`` features and two classes with unit
weights: the same Fisher–Yates draws of features (scikit-learn's xorshift ``rand_r``,
seeded by its one ``randint`` from the estimator's ``RandomState``), the same constant-
feature bookkeeping carried from node to node, the same tie rule (a later split replaces
the best only when strictly better), the same thresholds (the mean of two neighbouring
values in double precision) and the same stopping rules. The tests pin it to
scikit-learn, tree for tree, on random and planted data (``tests/test_tree_kernel.py``).

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.

References
----------
L. Breiman, J. Friedman, R. Olshen and C. Stone, *Classification and Regression Trees*,
1984 (the CART splitting rule); scikit-learn's ``sklearn/tree/_splitter.pyx``
(``node_split_best``), ``_tree.pyx`` (``DepthFirstTreeBuilder``) and ``_criterion.pyx``
(``Gini``, ``Entropy``), which this kernel follows line for line.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._common import _argsort

__all__ = ["grow_tree", "dense_ranks", "RAND_R_MAX"]

RAND_R_MAX = 2147483647          # scikit-learn's bound for its rand_r seeds and draws
_FEATURE_THRESHOLD = np.float32(1e-7)
_EPSILON = np.finfo(np.float64).eps
_MASK32 = 0xFFFFFFFF


@njit(cache=True)
def _rand_int(low, high, state):
    """``low + rand_r(state) % (high - low)``: scikit-learn's 32-bit xorshift draw."""
    s = state[0]
    if s == 0:
        s = 1
    s ^= (s << 13) & _MASK32
    s ^= s >> 17
    s ^= (s << 5) & _MASK32
    state[0] = s
    return low + (s % (RAND_R_MAX + 1)) % (high - low)


@njit(cache=True)
def _impurity(c0, c1, w, entropy):
    """The node impurity of class counts ``c0, c1`` over weight ``w`` (Gini, or entropy in bits)."""
    if entropy:
        e = 0.0
        if c0 > 0.0:
            p = c0 / w
            e -= p * (math.log(p) / math.log(2.0))
        if c1 > 0.0:
            p = c1 / w
            e -= p * (math.log(p) / math.log(2.0))
        return e
    sq = 0.0
    sq += c0 * c0
    sq += c1 * c1
    return 0.0 + (1.0 - sq / (w * w))


@njit(cache=True)
def _counts(y, samples, start, end):
    """The class counts (``False``, ``True``) of ``samples[start:end]``."""
    c0 = 0.0
    c1 = 0.0
    for i in range(start, end):
        if y[samples[i]]:
            c1 += 1.0
        else:
            c0 += 1.0
    return c0, c1


@njit(cache=True)
def _proxy(l0, l1, c0, c1, wn, entropy):
    """scikit-learn's proxy of a split's impurity improvement: ``l0, l1`` of the node's ``c0, c1`` go left."""
    wl = l0 + l1
    wr = wn - wl
    return -wr * _impurity(c0 - l0, c1 - l1, wr, entropy) - wl * _impurity(l0, l1, wl, entropy)


@njit(cache=True)
def dense_ranks(X):
    """Each column's values as dense ranks: ``rank[i, j]`` is the place of ``X[i, j]`` among column ``j``'s
    distinct values ``value[j, :n_values[j]]`` (ascending).

    A column of integers within a range of at most ``4 * n_samples`` is ranked by counting;
    any other column by sorting.

    Parameters
    ----------
    X : ndarray of float32, shape (n_samples, n_features)

    Returns
    -------
    rank : ndarray of int32, shape (n_samples, n_features)
    value : ndarray of float32, shape (n_features, max n_values)
        Row ``j`` holds column ``j``'s distinct values, ascending, zero-padded.
    n_values : ndarray of int64, shape (n_features,)

    Examples
    --------
    >>> import numpy as np
    >>> rank, value, n_values = dense_ranks(np.array([[3.0, 0.5], [1.0, 0.5], [3.0, -2.0]], dtype=np.float32))
    >>> rank.tolist(), value[0, :n_values[0]].tolist(), value[1, :n_values[1]].tolist()
    ([[1, 1], [0, 1], [1, 0]], [1.0, 3.0], [-2.0, 0.5])
    """
    n, n_features = X.shape
    rank = np.empty((n, n_features), np.int32)
    value = np.empty((n_features, n + 1), np.float32)
    n_values = np.empty(n_features, np.int64)
    for j in range(n_features):
        n_values[j] = 0
        for i in range(n + 1):
            value[j, i] = 0.0
    for j in range(n_features):
        if n == 0:
            continue
        lo = X[0, j]
        hi = X[0, j]
        integral = True
        for i in range(n):
            v = X[i, j]
            if v < lo:
                lo = v
            if v > hi:
                hi = v
            integral = integral and v == math.floor(v)
        if integral and hi - lo <= 4.0 * n:
            span = int(hi - lo) + 1
            index = np.empty(span, np.int64)
            for d in range(span):
                index[d] = -1
            for i in range(n):
                index[int(X[i, j] - lo)] = 0
            k = 0
            for d in range(span):
                if index[d] == 0:
                    index[d] = k
                    value[j, k] = lo + np.float32(d)
                    k += 1
            for i in range(n):
                rank[i, j] = index[int(X[i, j] - lo)]
            n_values[j] = k
            continue
        col = np.empty(n, np.float32)
        for i in range(n):
            col[i] = X[i, j]
        order = np.empty(n, np.int64)
        _argsort(col, n, order)
        k = -1
        for i in range(n):
            v = col[order[i]]
            if k < 0 or v != value[j, k]:
                k += 1
                value[j, k] = v
            rank[order[i], j] = k
        n_values[j] = k + 1
    width = 1
    for j in range(n_features):
        if n_values[j] > width:
            width = n_values[j]
    out = np.empty((n_features, width), np.float32)
    for j in range(n_features):
        for i in range(width):
            out[j, i] = value[j, i]
    return rank, out, n_values


@njit(cache=True)
def grow_tree(X, y, rank, value, n_values, max_depth, min_samples_leaf, entropy, seed):
    """The depth-first decision tree of two-class labels ``y`` on features ``X``.

    Parameters
    ----------
    X : ndarray of float32, shape (n_samples, n_features)
    y : ndarray of bool, shape (n_samples,)
        Both classes present.
    rank, value, n_values : ndarray
        :func:`dense_ranks` of ``X`` (or of a matrix whose rows ``X`` are, with those
        rows of ``rank``): a node's candidate splits are read off a histogram over a column's
        distinct values where they are few against the node's samples, and off the sorted
        values elsewhere; both give the same split.
    max_depth : int
        The depth bound (scikit-learn's ``None`` is ``2**31 - 1``).
    min_samples_leaf : int
    entropy : bool
        The entropy criterion (``"entropy"``/``"log_loss"``); Gini otherwise.
    seed : int
        The splitter's ``rand_r`` state: ``RandomState.randint(0, RAND_R_MAX)`` of the
        estimator's generator.

    Returns
    -------
    left, right, feature : ndarray of int64, shape (n_nodes,)
        Children (-1 at a leaf) and split feature (-2 at a leaf), nodes in depth-first
        order (a node, its left subtree, its right subtree), as ``tree_`` numbers them.
    threshold : ndarray of float64
        Go left where ``X[:, feature] <= threshold`` (-2 at a leaf).
    count : ndarray of float64, shape (n_nodes, 2)
        The node's samples of each class (``False``, ``True``).

    Examples
    --------
    The tree scikit-learn grows with ``random_state=0``:

    >>> import numpy as np
    >>> X = np.array([[0.0, 1.0], [1.0, 1.0], [2.0, 0.0], [3.0, 0.0]], dtype=np.float32)
    >>> y = np.array([True, True, False, True])
    >>> rank, value, n_values = dense_ranks(X)
    >>> seed = np.random.RandomState(0).randint(0, RAND_R_MAX)
    >>> left, right, feature, threshold, count = grow_tree(X, y, rank, value, n_values, 2**31 - 1, 1, False, seed)
    >>> left.tolist(), feature.tolist(), threshold.tolist()
    ([1, 2, -1, -1, -1], [1, 0, -2, -2, -2], [0.5, 2.5, -2.0, -2.0, -2.0])
    >>> count[:, 1].tolist()
    [3.0, 1.0, 0.0, 1.0, 2.0]
    """
    n, n_features = X.shape
    min_samples_split = 2 * min_samples_leaf if min_samples_leaf > 1 else 2
    state = np.empty(1, np.int64)
    state[0] = seed
    samples = np.empty(n, np.int64)
    for i in range(n):
        samples[i] = i
    features = np.empty(n_features, np.int64)
    for i in range(n_features):
        features[i] = i
    constant_features = np.empty(n_features, np.int64)
    wN = float(n)

    cap = 2 * n + 1
    left = np.empty(cap, np.int64)
    right = np.empty(cap, np.int64)
    feature = np.empty(cap, np.int64)
    threshold = np.empty(cap, np.float64)
    count = np.empty((cap, 2), np.float64)
    # the builder's stack: start, end, depth, parent, is_left, n_constant_features; impurity
    st_i = np.empty((cap, 6), np.int64)
    st_imp = np.empty(cap)
    top = 0
    st_i[top, 0] = 0
    st_i[top, 1] = n
    st_i[top, 2] = 0
    st_i[top, 3] = -1
    st_i[top, 4] = 0
    st_i[top, 5] = 0
    st_imp[top] = np.inf
    top += 1
    n_nodes = 0
    first = True
    vals = np.empty(n, np.float32)
    order = np.empty(n, np.int64)
    fv = np.empty(n, np.float32)
    labs = np.empty(n, np.bool_)
    b0 = np.empty(value.shape[1] + 1, np.float64)
    b1 = np.empty(value.shape[1] + 1, np.float64)
    for k in range(value.shape[1] + 1):
        b0[k] = 0.0
        b1[k] = 0.0

    while top > 0:
        top -= 1
        start = st_i[top, 0]
        end = st_i[top, 1]
        depth = st_i[top, 2]
        parent = st_i[top, 3]
        is_left = st_i[top, 4]
        n_known = st_i[top, 5]
        impurity = st_imp[top]
        m = end - start
        c0, c1 = _counts(y, samples, start, end)
        wn = c0 + c1
        is_leaf = depth >= max_depth or m < min_samples_split or m < 2 * min_samples_leaf
        if first:
            impurity = _impurity(c0, c1, wn, entropy)
            first = False
        is_leaf = is_leaf or impurity <= _EPSILON

        best_pos = end
        best_feat = 0
        best_thr = 0.0
        imp_left = np.inf
        imp_right = np.inf
        improvement = -np.inf
        n_total = n_known
        if not is_leaf:
            # ---- node_split_best: draw features without replacement (Fisher-Yates)
            best_proxy = -np.inf
            f_i = n_features
            n_visited = 0
            n_found = 0
            n_drawn = 0
            while f_i > n_total and (n_visited < n_features or n_visited <= n_found + n_drawn):
                n_visited += 1
                f_j = _rand_int(np.int64(n_drawn), f_i - n_found, state)
                if f_j < n_known:
                    t = features[n_drawn]
                    features[n_drawn] = features[f_j]
                    features[f_j] = t
                    n_drawn += 1
                    continue
                f_j += n_found
                f = features[f_j]
                K = n_values[f]
                if K <= 4 * m:
                    # a histogram of the node's classes over the column's distinct values (no sort)
                    for i in range(start, end):
                        s = samples[i]
                        if y[s]:
                            b1[rank[s, f]] += 1.0
                        else:
                            b0[rank[s, f]] += 1.0
                    kmin = 0
                    while b0[kmin] + b1[kmin] == 0.0:
                        kmin += 1
                    kmax = K - 1
                    while b0[kmax] + b1[kmax] == 0.0:
                        kmax -= 1
                    constant = value[f, kmax] <= value[f, kmin] + _FEATURE_THRESHOLD
                    if not constant:
                        l0 = b0[kmin]
                        l1 = b1[kmin]
                        prev = kmin
                        for k in range(kmin + 1, kmax + 1):
                            if b0[k] + b1[k] == 0.0:
                                continue
                            if value[f, k] > value[f, prev] + _FEATURE_THRESHOLD:
                                p = int(l0 + l1)
                                if p >= min_samples_leaf and m - p >= min_samples_leaf:
                                    proxy = _proxy(l0, l1, c0, c1, wn, entropy)
                                    if proxy > best_proxy:
                                        best_proxy = proxy
                                        best_thr = value[f, prev] * 1.0 / 2.0 + value[f, k] * 1.0 / 2.0
                                        best_pos = start + p
                                        best_feat = f
                            l0 += b0[k]
                            l1 += b1[k]
                            prev = k
                    for k in range(kmin, kmax + 1):
                        b0[k] = 0.0
                        b1[k] = 0.0
                else:
                    # many distinct values for few samples: sort the node's values
                    for i in range(m):
                        vals[i] = X[samples[start + i], f]
                    _argsort(vals, m, order)
                    for i in range(m):
                        fv[i] = vals[order[i]]
                        labs[i] = y[samples[start + order[i]]]
                    constant = fv[m - 1] <= fv[0] + _FEATURE_THRESHOLD
                    if not constant:
                        l0 = 0.0
                        l1 = 0.0
                        done = 0          # samples counted into the left side so far
                        p = 0
                        while p < m:
                            p += 1
                            while p < m and fv[p] <= fv[p - 1] + _FEATURE_THRESHOLD:
                                p += 1
                            if p == m:
                                continue
                            if p < min_samples_leaf or m - p < min_samples_leaf:
                                continue
                            while done < p:
                                if labs[done]:
                                    l1 += 1.0
                                else:
                                    l0 += 1.0
                                done += 1
                            proxy = _proxy(l0, l1, c0, c1, wn, entropy)
                            if proxy > best_proxy:
                                best_proxy = proxy
                                best_thr = fv[p - 1] * 1.0 / 2.0 + fv[p] * 1.0 / 2.0
                                best_pos = start + p
                                best_feat = f
                if constant:
                    t = features[f_j]
                    features[f_j] = features[n_total]
                    features[n_total] = t
                    n_found += 1
                    n_total += 1
                    continue
                f_i -= 1
                t = features[f_i]
                features[f_i] = features[f_j]
                features[f_j] = t
            if best_pos < end:
                # partition the node's samples, left where the feature is at most the threshold
                lo = start
                hi = end
                while lo < hi:
                    if X[samples[lo], best_feat] * 1.0 <= best_thr:
                        lo += 1
                    else:
                        hi -= 1
                        t = samples[lo]
                        samples[lo] = samples[hi]
                        samples[hi] = t
                l0, l1 = _counts(y, samples, start, best_pos)
                wl = l0 + l1
                wr = wn - wl
                imp_left = _impurity(l0, l1, wl, entropy)
                imp_right = _impurity(c0 - l0, c1 - l1, wr, entropy)
                improvement = (wn / wN) * (impurity - (wr / wn * imp_right) - (wl / wn * imp_left))
            # the known constants keep their order for siblings and children; add the new ones
            for i in range(n_known):
                features[i] = constant_features[i]
            for i in range(n_known, n_known + n_found):
                constant_features[i] = features[i]
            is_leaf = best_pos >= end or improvement + _EPSILON < 0.0

        node = n_nodes
        n_nodes += 1
        if parent >= 0:
            if is_left:
                left[parent] = node
            else:
                right[parent] = node
        left[node] = -1
        right[node] = -1
        feature[node] = -2
        threshold[node] = -2.0
        count[node, 0] = c0
        count[node, 1] = c1
        if not is_leaf:
            feature[node] = best_feat
            threshold[node] = best_thr
            for is_left in range(2):     # the right child below the left one: the left subtree is grown first
                st_i[top, 0] = start if is_left else best_pos
                st_i[top, 1] = best_pos if is_left else end
                st_i[top, 2] = depth + 1
                st_i[top, 3] = node
                st_i[top, 4] = is_left
                st_i[top, 5] = n_total
                st_imp[top] = imp_left if is_left else imp_right
                top += 1
    return left[:n_nodes], right[:n_nodes], feature[:n_nodes], threshold[:n_nodes], count[:n_nodes]
