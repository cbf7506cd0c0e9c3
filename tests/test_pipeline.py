"""The whole method as one Pipeline: fit/predict, CV, grid search, persistence, accuracy."""

from __future__ import annotations

import pickle

import joblib
import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, cross_val_score

from skslice import render_view, slicing_pipeline, viewpoint_grid
from skslice.datasets import load_meshes, make_training_views, occlude_views

SMALL = ["004_sugar_box", "005_tomato_soup_can", "025_mug"]
SIX = [
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "025_mug",
    "061_foam_brick",
]


@pytest.fixture(scope="module")
def small_views():
    meshes = load_meshes(SMALL)
    X, y = make_training_views(
        meshes, azimuth_step=45, elevation_step=40, mirror=False, random_state=0, progress=False
    )
    return meshes, X, np.asarray(y)


def held_out(meshes, step, offset):
    X, y = [], []
    for name, mesh in meshes.items():
        for az, el in viewpoint_grid(step, step, offset=(offset, offset)):
            X.append(render_view(mesh, az, el))
            y.append(name)
    return X, np.asarray(y)


def test_fit_predict_on_clouds(small_views):
    _meshes, X, y = small_views
    pipe = slicing_pipeline(n_jobs=1).fit(X, y)
    assert pipe.named_steps["image"].n_slices_ == pipe.named_steps["library"].n_slices_
    assert set(pipe.predict(X[:6])) <= set(SMALL)
    assert pipe.score(X, y) >= 0.9
    proba = pipe.predict_proba(X[:5])
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


def test_an_answer_does_not_depend_on_the_rest_of_the_batch(small_views):
    """Each cloud gets the same probabilities alone, in a batch, or in another order.

    Regression: the per-slice PCA projected by BLAS, whose rounding of a row
    depends on the batch; identical padded images then got features a few
    ulps apart, the trees split between them, and 3 of 22 OCID instances
    changed answer with the batch.
    """
    meshes, X, y = small_views
    occluded = occlude_views(X, hidden=(0.2, 0.6), random_state=1)
    pipe = slicing_pipeline(n_jobs=1).fit(X + occluded, np.concatenate([y, y]))
    T, _ = held_out(meshes, 60, 17)
    T = T + occlude_views(T, hidden=(0.3, 0.5), random_state=3)
    batch = pipe.predict_proba(T)
    alone = np.vstack([pipe.predict_proba([c]) for c in T])
    np.testing.assert_array_equal(alone, batch)
    np.testing.assert_array_equal(pipe.predict_proba(T[::-1])[::-1], batch)
    np.testing.assert_array_equal(pipe.predict_proba(T[:7] + X[:40])[:7], batch[:7])
    # the cause, directly: the library's reduced features of a sample are the same
    # alone and in a batch, to the bit
    lib = pipe.named_steps["library"]
    D = pipe[:-1].transform(T + X)
    together, _ = lib._reduce(D)
    every = T + X
    for i in range(0, len(D), 7):
        alone, _ = lib._reduce(D[i : i + 1])
        np.testing.assert_array_equal(alone[0], together[i])
        # and so are its descriptor's images
        one = np.asarray(pipe[:-1].transform([every[i]]))[0]
        np.testing.assert_array_equal(one, np.asarray(D)[i])


def test_pickle_and_joblib_round_trip(small_views, tmp_path):
    _meshes, X, y = small_views
    pipe = slicing_pipeline().fit(X, y)
    again = pickle.loads(pickle.dumps(pipe))
    np.testing.assert_array_equal(again.predict_proba(X), pipe.predict_proba(X))
    joblib.dump(pipe, tmp_path / "pipe.joblib")
    loaded = joblib.load(tmp_path / "pipe.joblib")
    np.testing.assert_array_equal(loaded.predict(X), pipe.predict(X))


def test_cross_val_score_and_grid_search(small_views):
    _meshes, X, y = small_views
    scores = cross_val_score(slicing_pipeline(), X, y, cv=3)
    assert scores.shape == (3,)
    assert (scores > 0.5).all()
    grid = GridSearchCV(
        slicing_pipeline(),
        {
            "slice__thickness": [0.03, 0.05],
            "persistence__column_width": [0.01],
            "image__pixel_size": [0.01],
        },
        cv=2,
    ).fit(X, y)
    assert set(grid.cv_results_["param_slice__thickness"]) == {0.03, 0.05}
    assert grid.best_estimator_.named_steps["slice"].thickness in (0.03, 0.05)


def test_parameters_and_errors():
    pipe = slicing_pipeline(slice__thickness=0.05, library__slice_components=8, n_jobs=2)
    params = pipe.get_params()
    assert params["slice__thickness"] == 0.05
    assert params["library__slice_components"] == 8
    assert params["persistence__n_jobs"] == 2
    assert params["library__n_jobs"] == 2
    with pytest.raises(ValueError, match="unknown pipeline parameters"):
        slicing_pipeline(thickness=0.05)
    with pytest.raises(ValueError, match="unknown pipeline parameters"):
        slicing_pipeline(slicer__thickness=0.05)


def test_the_ablation_benchmark_compares_its_configurations(monkeypatch):
    """benchmarks/bench_ablation.py on a tiny grid: each configuration scored on the same views."""
    from pathlib import Path

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1]))
    from benchmarks.bench_ablation import CONFIGS, ablation

    results = ablation(objects=SMALL, step=90, test_step=120, n_jobs=1)
    assert list(results) == list(CONFIGS)
    n = {r[2] for r in results.values()}
    assert n == {len(SMALL) * len(viewpoint_grid(120, 120, offset=(10, 10)))}
    for clean, occ, _ in results.values():
        assert 0 <= clean <= 1
        assert 0 <= occ <= 1


def test_an_occluded_view_is_answered_from_its_observed_count_up(small_views):
    # (that its occluded end is turned last: test_normalize)
    meshes, X, y = small_views
    pipe = slicing_pipeline(n_jobs=1).fit(X, y)
    Xt, _ = held_out(meshes, 90, 20)
    cut = occlude_views(Xt, hidden=(0.4, 0.5), random_state=0)
    described = pipe[:-1].transform(cut)
    lib = pipe[-1]
    K = lib.n_slices_
    lib.set_params(combine="max")  # the most confident model answers
    assert described.turned is not None  # ViewNormalizer(occluded_end="both"), the default
    for observed, entries in zip(described.n_observed_slices, lib.explain(described)):
        k0 = min(max(int(observed), 1), K)
        as_normalised = [e["n_slices"] for e in entries if not e["turned"]]
        assert as_normalised == list(range(k0, K + 1))
        chosen = [e for e in entries if e["chosen"]]
        assert len(chosen) == 1
        assert chosen[0]["probability"] == max(e["probability"] for e in entries)
    lib.set_params(combine="mean")
    # the published rule consults the observed count alone
    lib.set_params(slice_rule="occlusion")
    assert all(len([c for c in e if not c["turned"]]) == 1 for e in lib.explain(described))
