"""The boosted models' trees of a fitted library stored as a few stacked arrays.

A fitted ``HistGradientBoostingClassifier`` holds three small arrays per tree
(its nodes and two categorical bitsets) and one array of bin thresholds per
feature. A skops file stores and audits every array as a member of its own:
about 11,000 for a library of the 25 bundled objects, most of the time it
takes to load. :func:`stack_trees` returns a copy of a state whose boosted
models hold each of these kinds as one concatenated array, with the counts
that split it again (six arrays a model); :func:`unstack_trees` rebuilds the
trees in place, after checking that the arrays make well-formed trees (dtypes,
counts, and child, feature and bitset indices within their tree), so that a
tampered file is refused before a tree is built. The library's
``__getstate__`` and ``__setstate__`` use them, so that skops files, pickles
and copies all hold the stacked form, and states stored before (one array a
tree) load as they are.
"""

from __future__ import annotations

import copy

import numpy as np

__all__ = ["stack_trees", "unstack_trees"]

#: The attribute of a stored boosted model that holds its stacked trees.
STACKED = "_skslice_stacked_trees"
_KEYS = ("nodes", "binned_bitsets", "raw_bitsets", "counts", "thresholds", "threshold_counts")


def _objects(root):
    """Yield each object reachable from ``root`` (attributes, lists, tuples, dicts) once."""
    seen: set[int] = set()
    stack = [root]
    while stack:
        obj = stack.pop()
        if id(obj) in seen or obj is None or isinstance(obj, (str, bytes, int, float)):
            continue
        seen.add(id(obj))
        yield obj
        if isinstance(obj, dict):
            stack.extend(obj.values())
        elif isinstance(obj, (list, tuple, set, frozenset)):
            stack.extend(obj)
        elif not isinstance(obj, np.ndarray) and isinstance(getattr(obj, "__dict__", None), dict):
            stack.extend(vars(obj).values())


def _boosting():
    from sklearn.ensemble._hist_gradient_boosting.gradient_boosting import (
        BaseHistGradientBoosting,
    )

    return BaseHistGradientBoosting


def _without(obj, name: str, **extra):
    """Return a new object of ``obj``'s type with its attributes but ``name``, plus ``extra``."""
    new = type(obj).__new__(type(obj))
    new.__dict__.update({k: v for k, v in vars(obj).items() if k != name}, **extra)
    return new


def _stacked(model):
    """Return a copy of a fitted boosted model with its trees and thresholds stacked."""
    trees = [tree for row in model._predictors for tree in row]
    counts = [
        (len(t.nodes), len(t.binned_left_cat_bitsets), len(t.raw_left_cat_bitsets)) for t in trees
    ]
    thresholds = model._bin_mapper.bin_thresholds_
    stacked = {
        "nodes": np.concatenate([t.nodes for t in trees]),
        "binned_bitsets": np.concatenate([t.binned_left_cat_bitsets for t in trees]),
        "raw_bitsets": np.concatenate([t.raw_left_cat_bitsets for t in trees]),
        "counts": np.array(counts, dtype=np.int64).reshape(len(model._predictors), -1, 3),
        "thresholds": np.concatenate([np.asarray(t, dtype=np.float64) for t in thresholds]),
        "threshold_counts": np.array([len(t) for t in thresholds], dtype=np.int64),
    }
    mapper = _without(model._bin_mapper, "bin_thresholds_")
    return _without(model, "_predictors", _bin_mapper=mapper, **{STACKED: stacked})


def stack_trees(state):
    """Return a copy of ``state`` whose boosted models hold their trees stacked.

    Arrays are shared with ``state``, not copied; ``state`` is left as it is.
    """
    boosting = _boosting()
    memo: dict[int, object] = {}
    for obj in _objects(state):
        if isinstance(obj, np.ndarray):
            memo[id(obj)] = obj
        elif isinstance(obj, boosting) and getattr(obj, "_predictors", None):
            memo[id(obj)] = _stacked(obj)
    return copy.deepcopy(state, memo)


def _check(ok, what: str) -> None:
    if not ok:
        raise ValueError(
            f"the stacked trees of a boosted model are malformed ({what}): the file may "
            "have been tampered with"
        )


def _checked(stacked) -> dict:
    """Return ``stacked`` once its arrays are checked to make well-formed trees."""
    from sklearn.ensemble._hist_gradient_boosting.common import PREDICTOR_RECORD_DTYPE

    _check(isinstance(stacked, dict) and sorted(stacked) == sorted(_KEYS), "keys")
    _check(all(isinstance(stacked[k], np.ndarray) for k in _KEYS), "types")
    nodes, binned, raw, counts, thresholds, per_feature = (stacked[k] for k in _KEYS)
    _check(nodes.dtype == PREDICTOR_RECORD_DTYPE and nodes.ndim == 1, "nodes")
    for bits in (binned, raw):
        _check(bits.dtype == np.uint32 and bits.ndim == 2 and bits.shape[1] == 8, "bitsets")
    _check(thresholds.dtype == np.float64 and thresholds.ndim == 1, "thresholds")
    for c in (counts, per_feature):
        _check(c.dtype == np.int64 and (c >= 0).all(), "counts")
    _check(counts.ndim == 3 and counts.shape[2] == 3 and counts.size > 0, "counts")
    sizes = counts.reshape(-1, 3)
    _check((sizes[:, 0] > 0).all(), "empty tree")
    _check([len(nodes), len(binned), len(raw)] == sizes.sum(axis=0).tolist(), "counts")
    _check(per_feature.ndim == 1 and per_feature.sum() == len(thresholds), "thresholds")
    split = ~nodes["is_leaf"].astype(bool)
    n_nodes = np.repeat(sizes[:, 0], sizes[:, 0])
    _check((nodes["left"][split] < n_nodes[split]).all(), "child index")
    _check((nodes["right"][split] < n_nodes[split]).all(), "child index")
    feature = nodes["feature_idx"][split]
    _check(((feature >= 0) & (feature < len(per_feature))).all(), "feature index")
    categorical = split & nodes["is_categorical"].astype(bool)
    n_bitsets = np.repeat(np.minimum(sizes[:, 1], sizes[:, 2]), sizes[:, 0])
    _check((nodes["bitset_idx"][categorical] < n_bitsets[categorical]).all(), "bitset index")
    return stacked


def _parts(array: np.ndarray, counts: np.ndarray) -> list:
    return np.split(array, np.cumsum(counts)[:-1]) if len(counts) else []


def _unstacked(model, stacked: dict) -> None:
    """Give ``model`` its trees and thresholds back from checked stacked arrays."""
    from sklearn.ensemble._hist_gradient_boosting.predictor import TreePredictor

    counts = stacked["counts"]
    sizes = counts.reshape(-1, 3)
    parts = [_parts(stacked[k], sizes[:, i]) for i, k in enumerate(_KEYS[:3])]
    trees = [TreePredictor(n, b, r) for n, b, r in zip(*parts)]
    per_iteration = counts.shape[1]
    model._predictors = [trees[i : i + per_iteration] for i in range(0, len(trees), per_iteration)]
    model._bin_mapper.bin_thresholds_ = _parts(stacked["thresholds"], stacked["threshold_counts"])


def unstack_trees(state):
    """Rebuild in place the trees that :func:`stack_trees` stacked; return ``state``.

    Raises
    ------
    ValueError
        When stacked trees are found on an object that is not a boosted model,
        or their arrays do not make well-formed trees.
    """
    boosting = _boosting()
    found = [o for o in _objects(state) if STACKED in (getattr(o, "__dict__", None) or {})]
    for obj in found:
        _check(isinstance(obj, boosting) and hasattr(obj, "_bin_mapper"), "not a boosted model")
        _unstacked(obj, _checked(vars(obj).pop(STACKED)))
    return state
