"""The library's boosted trees stored stacked: files, pickles, copies; old files; tampering."""

from __future__ import annotations

import copy
import io
import pickle
import zipfile

import numpy as np
import pytest
from sklearn.ensemble._hist_gradient_boosting.common import PREDICTOR_RECORD_DTYPE
from sklearn.ensemble._hist_gradient_boosting.gradient_boosting import BaseHistGradientBoosting

import skslice._library
from skslice._trees import STACKED, _objects, unstack_trees
from skslice.datasets import load_meshes
from skslice.training import (
    TrainingConfig,
    load_library,
    save_library,
    train_library,
    training_set,
)

# three classes: three trees an iteration
OBJECTS = ["025_mug", "058_golf_ball", "077_rubiks_cube"]
CONFIG = TrainingConfig(azimuth_step=120, elevation_step=80, mirror=False, view_sets=None)


@pytest.fixture(scope="module")
def meshes():
    return load_meshes(OBJECTS)


@pytest.fixture(scope="module")
def pipe(meshes):
    return train_library(meshes, CONFIG)


@pytest.fixture(scope="module")
def views(meshes):
    return training_set(meshes, CONFIG)[0]


@pytest.fixture(scope="module")
def saved(pipe, tmp_path_factory):
    return save_library(pipe, tmp_path_factory.mktemp("lib") / "lib.skops")


def _boosted(obj) -> list:
    return [o for o in _objects(obj) if isinstance(o, BaseHistGradientBoosting)]


def _arrays(path) -> int:
    with zipfile.ZipFile(path) as zf:
        return sum(n.endswith(".npy") for n in zf.namelist())


def _same_models(a, b) -> None:
    models_a, models_b = _boosted(a), _boosted(b)
    assert len(models_a) == len(models_b) > 0
    for ma, mb in zip(models_a, models_b):
        assert sorted(vars(ma)) == sorted(vars(mb))
        trees_a = [t for row in ma._predictors for t in row]
        trees_b = [t for row in mb._predictors for t in row]
        assert [len(row) for row in ma._predictors] == [len(row) for row in mb._predictors]
        for ta, tb in zip(trees_a, trees_b, strict=True):
            assert ta.nodes.dtype == tb.nodes.dtype == PREDICTOR_RECORD_DTYPE
            assert np.array_equal(ta.nodes, tb.nodes)
            assert np.array_equal(ta.binned_left_cat_bitsets, tb.binned_left_cat_bitsets)
            assert np.array_equal(ta.raw_left_cat_bitsets, tb.raw_left_cat_bitsets)
        thresholds = zip(ma._bin_mapper.bin_thresholds_, mb._bin_mapper.bin_thresholds_)
        assert all(np.array_equal(x, y) for x, y in thresholds)


def _counts(pipe) -> tuple[int, int, int]:
    models = _boosted(pipe)
    trees = sum(len(row) for m in models for row in m._predictors)
    features = sum(len(m._bin_mapper.bin_thresholds_) for m in models)
    return len(models), trees, features


def test_a_library_file_holds_the_trees_stacked_and_loads_them_back(pipe, saved, views):
    _, n_trees, _ = _counts(pipe)
    assert n_trees == 3 * sum(len(m._predictors) for m in _boosted(pipe))
    lib = load_library(saved)
    _same_models(pipe, lib.pipeline)
    assert np.array_equal(lib.pipeline.predict_proba(views), pipe.predict_proba(views))
    with zipfile.ZipFile(saved) as zf:
        assert not any(b"TreePredictor" in zf.read(n) for n in zf.namelist())


def test_a_file_of_one_array_a_tree_still_loads(pipe, saved, views, tmp_path, monkeypatch):
    # as skslice wrote libraries before the trees were stacked
    with monkeypatch.context() as m:
        m.setattr(skslice._library, "stack_trees", lambda state: state)
        old = save_library(pipe, tmp_path / "old.skops")
    n_models, n_trees, n_features = _counts(pipe)
    # three arrays a tree and one a feature, against six a model
    assert _arrays(old) - _arrays(saved) == 3 * n_trees + n_features - 6 * n_models
    lib = load_library(old)
    _same_models(pipe, lib.pipeline)
    assert np.array_equal(lib.pipeline.predict_proba(views), pipe.predict_proba(views))


def test_pickles_and_copies_hold_the_trees_stacked(pipe, views):
    data = pickle.dumps(pipe)
    assert b"TreePredictor" not in data
    for again in (pickle.loads(data), copy.deepcopy(pipe)):
        _same_models(pipe, again)
        assert np.array_equal(again.predict_proba(views), pipe.predict_proba(views))


def test_stacking_leaves_the_library_as_it_is(pipe, views):
    before = {id(m): dict(vars(m)) for m in _boosted(pipe)}
    proba = pipe.predict_proba(views)
    state = pipe[-1].__getstate__()
    for model in _boosted(pipe):
        assert vars(model) == before[id(model)]
    stored = _boosted(state)
    assert len(stored) == len(before)
    for model in stored:
        assert not hasattr(model, "_predictors")
        assert not hasattr(model._bin_mapper, "bin_thresholds_")
        assert len(vars(model)[STACKED]) == 6
    assert np.array_equal(pipe.predict_proba(views), proba)


def _stored_model(pipe):
    return copy.deepcopy(_boosted(pipe[-1].__getstate__())[0])


def _split_node(model) -> int:
    return int(np.flatnonzero(vars(model)[STACKED]["nodes"]["is_leaf"] == 0)[0])


def _edit(name):
    def edit(model):
        stacked = vars(model)[STACKED]
        if name == "child":
            stacked["nodes"]["left"][_split_node(model)] = stacked["counts"][0, 0, 0]
        elif name == "feature":
            stacked["nodes"]["feature_idx"][_split_node(model)] = len(stacked["threshold_counts"])
        elif name == "counts":
            stacked["counts"][0, 0, 0] += 1
        elif name == "dtype":
            stacked["nodes"] = np.zeros(len(stacked["nodes"]), dtype=[("value", "<f8")])
        elif name == "keys":
            del stacked["raw_bitsets"]
        elif name == "thresholds":
            stacked["threshold_counts"][0] += 1

    return edit


@pytest.mark.parametrize(
    ("name", "what"),
    [
        ("child", "child index"),
        ("feature", "feature index"),
        ("counts", "counts"),
        ("dtype", "nodes"),
        ("keys", "keys"),
        ("thresholds", "thresholds"),
    ],
)
def test_malformed_stacked_trees_are_refused(pipe, name, what):
    model = _stored_model(pipe)
    unstack_trees({"m": _stored_model(pipe)})  # unedited: rebuilt
    _edit(name)(model)
    with pytest.raises(ValueError, match=rf"malformed \({what}\).*tampered"):
        unstack_trees({"m": model})


def test_stacked_trees_on_another_object_are_refused(pipe):
    other = skslice.DepthNoise()
    vars(other)[STACKED] = vars(_stored_model(pipe))[STACKED]
    with pytest.raises(ValueError, match="not a boosted model"):
        unstack_trees([other])


def test_a_tampered_tree_in_a_file_is_refused(saved, tmp_path):
    bad = tmp_path / "bad.skops"
    with zipfile.ZipFile(saved) as zin, zipfile.ZipFile(bad, "w") as zout:
        edited = 0
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith(".npy"):
                array = np.load(io.BytesIO(data))
                if array.dtype == PREDICTOR_RECORD_DTYPE and not edited:
                    split = np.flatnonzero(array["is_leaf"] == 0)[0]
                    array["right"][split] = len(array) + 5
                    out = io.BytesIO()
                    np.save(out, array)
                    data, edited = out.getvalue(), 1
            zout.writestr(item, data)
    assert edited
    with pytest.raises(ValueError, match=r"not readable.*child index.*tampered"):
        load_library(bad)
