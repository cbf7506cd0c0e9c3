"""The same code on a Dask cluster: joblib's dask backend gives the local results.

One ``LocalCluster`` of two worker processes serves the module. Each check runs the work
locally (loky) and under ``joblib.parallel_config(backend="dask")``, asserts that the tasks
ran on the cluster's workers, and that the results are identical.
"""

import joblib
import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, StratifiedKFold

distributed = pytest.importorskip(
    "dask.distributed", reason="dask[distributed] is not installed (extra 'distributed')"
)

from skslice import (  # noqa: E402
    DescriptorBatch,
    ObjectUnityLibrary,
    fit_in_chunks,
    slicing_pipeline,
    transform_in_chunks,
)
from skslice.datasets import load_meshes, make_training_views  # noqa: E402

# the chunks of clouds travel inside the task graph; dask warns about graphs over 10 MB
pytestmark = pytest.mark.filterwarnings("ignore:Sending large graph:UserWarning")

MESHES = ["003_cracker_box", "005_tomato_soup_can"]
GRID = {"azimuth_step": 90, "elevation_step": 40}  # 20 viewpoints x 4 mirrors per mesh


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def meshes():
    return load_meshes(MESHES)


@pytest.fixture(scope="module")
def views(meshes):
    return make_training_views(meshes, progress=False, **GRID)


@pytest.fixture(scope="module")
def descriptors(views):
    X, _ = views
    return slicing_pipeline()[:-1].fit_transform(X)


def on_cluster(client, func):
    """Run ``func`` on the dask backend; return its result and the workers that ran tasks."""
    with joblib.parallel_config(backend="dask"), distributed.get_task_stream(client) as ts:
        out = func()
    return out, [t["worker"] for t in ts.data]


def check_ran_on(client, workers, at_least):
    assert len(workers) >= at_least
    assert set(workers) <= set(client.scheduler_info()["workers"])


def same_clouds(a, b):
    return len(a) == len(b) and all(
        np.array_equal(p.points, q.points)
        and np.array_equal(p.boundary, q.boundary)
        and p.view_set == q.view_set
        and p.mirror == q.mirror
        for p, q in zip(a, b)
    )


def test_training_views(client, meshes, views):
    X, y = views
    (Xd, yd), workers = on_cluster(
        client, lambda: make_training_views(meshes, n_jobs=2, progress=False, **GRID)
    )
    # one task per chunk of views (the 20 views of a mesh fit in one chunk)
    check_ran_on(client, workers, len(MESHES))
    assert len(X) == 2 * 20 * 4
    assert same_clouds(X, Xd)
    np.testing.assert_array_equal(y, yd)


def test_descriptors(client, views, descriptors):
    X, _ = views
    local = slicing_pipeline(n_jobs=2)[:-1].fit_transform(X)
    dask, workers = on_cluster(client, lambda: slicing_pipeline(n_jobs=2)[:-1].fit_transform(X))
    # four transformers, each hands its 160 clouds over in chunks of >= 16
    check_ran_on(client, workers, 4 * 2)
    assert np.asarray(dask).shape == np.asarray(local).shape == (160, descriptors.shape[1])
    assert np.array_equal(np.asarray(local), np.asarray(descriptors))
    assert np.array_equal(np.asarray(dask), np.asarray(descriptors))
    np.testing.assert_array_equal(dask.n_observed_slices, descriptors.n_observed_slices)
    assert list(dask.view_sets) == list(descriptors.view_sets)
    # n_jobs=None follows the joblib context, as in scikit-learn
    default, workers = on_cluster(client, lambda: slicing_pipeline()[:-1].fit_transform(X))
    check_ran_on(client, workers, 4)
    assert np.array_equal(np.asarray(default), np.asarray(descriptors))


def test_transform_in_chunks(client, views, descriptors):
    X, y = views
    featurizer = slicing_pipeline()[:-1].fit(X)
    fused, workers = on_cluster(client, lambda: transform_in_chunks(featurizer, X, min_chunk=16))
    check_ran_on(client, workers, 8)  # 4 chunks per worker
    assert isinstance(fused, DescriptorBatch)
    assert len(fused) == 160
    assert np.array_equal(np.asarray(fused), np.asarray(descriptors))
    np.testing.assert_array_equal(fused.n_observed_slices, descriptors.n_observed_slices)
    np.testing.assert_array_equal(fused.viewed_face, descriptors.viewed_face)
    np.testing.assert_array_equal(fused.face_areas, descriptors.face_areas)
    assert list(fused.view_sets) == list(descriptors.view_sets)
    assert list(fused.occluded) == list(descriptors.occluded)
    # the fitted whole pipeline predicts in chunks too
    pipe = slicing_pipeline(library__view_sets=None).fit(X, y)
    labels, _ = on_cluster(
        client, lambda: transform_in_chunks(pipe, X, method="predict", min_chunk=16)
    )
    np.testing.assert_array_equal(labels, pipe.predict(X))
    # the estimator itself keeps its n_jobs
    featurizer.set_params(normalize__n_jobs=2)
    transform_in_chunks(featurizer, X[:10])
    assert featurizer.get_params()["normalize__n_jobs"] == 2


def test_fit_in_chunks(client, views):
    X, y = views
    local = slicing_pipeline(library__view_sets=None).fit(X, y)

    def fit():
        return fit_in_chunks(
            slicing_pipeline(library__view_sets=None), X, y, n_jobs=2, chunk_size=16
        )

    dask, workers = on_cluster(client, fit)
    check_ran_on(client, workers, len(X) // 16)  # one task per chunk of views
    np.testing.assert_array_equal(dask.predict_proba(X), local.predict_proba(X))
    lib, ref = dask.named_steps["library"], local.named_steps["library"]
    np.testing.assert_array_equal(lib.slice_pca_.components_, ref.slice_pca_.components_)


def test_library(client, views, descriptors):
    _, y = views
    local = ObjectUnityLibrary(n_jobs=2).fit(descriptors, y)
    dask, workers = on_cluster(client, lambda: ObjectUnityLibrary(n_jobs=2).fit(descriptors, y))
    assert sorted(dask.estimators_) == sorted(local.estimators_)
    check_ran_on(client, workers, 1)  # joblib may batch several models in a task
    np.testing.assert_array_equal(dask.predict(descriptors), local.predict(descriptors))
    np.testing.assert_array_equal(
        dask.predict_proba(descriptors), local.predict_proba(descriptors)
    )
    assert local.score(descriptors, y) > 0.7  # two objects: chance is 0.5


def test_grid_search(client, views):
    X, y = views
    params = {"slice__thickness": [0.03, 0.05]}

    def search():
        pipe = slicing_pipeline(library__view_sets=None, library__slice_rule="full")
        cv = StratifiedKFold(2, shuffle=True, random_state=0)
        return GridSearchCV(pipe, params, cv=cv, n_jobs=2).fit(X, y)

    local = search()
    dask, workers = on_cluster(client, search)
    check_ran_on(client, workers, 1)  # joblib may batch several fits in a task
    for key in ("split0_test_score", "split1_test_score", "mean_test_score", "rank_test_score"):
        np.testing.assert_array_equal(dask.cv_results_[key], local.cv_results_[key])
    assert dask.best_params_ == local.best_params_
    np.testing.assert_array_equal(dask.predict(X), local.predict(X))
    assert local.cv_results_["mean_test_score"].max() > 0.8


def test_parallel_workers(client):
    from skslice._parallel import parallel_workers

    assert parallel_workers(None) == 0
    assert parallel_workers(1) == 0
    with joblib.parallel_config(n_jobs=2):
        assert parallel_workers(None) == 2
    with joblib.parallel_config(backend="dask"):
        assert parallel_workers(None) == parallel_workers(-1) == 2  # the cluster's threads
        assert parallel_workers(1) == 0  # n_jobs=1 stays in this process


def test_streamed_training_diagrams(client, meshes):
    from skslice._descriptor import DiagramBatch
    from skslice.training import TrainingConfig, training_set
    from skslice.training._train import training_diagrams

    cfg = TrainingConfig(views="grid", **GRID)
    X, y = training_set(meshes, cfg)
    ref = DiagramBatch.from_records(slicing_pipeline()[:3].fit_transform(X))
    (got, yd), workers = on_cluster(
        client, lambda: training_diagrams(meshes, cfg, slicing_pipeline()[:3], n_jobs=2)
    )
    check_ran_on(client, workers, len(MESHES))  # one task per mesh's chunk of viewpoints
    np.testing.assert_array_equal(yd, y)
    for name in ("points", "slice_sizes", "n_slices", "occluded", "face_areas", "viewed_face"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
