"""The consultation table: every slice-count model's answer, both orientations, and rule replay."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sklearn.linear_model import LogisticRegression

from skslice import ObjectCloud, slicing_pipeline
from skslice.evaluation import ConsultationTable, consultation_table


def _cloud(kind: int, seed: int, occluded: bool, n: int = 1200) -> ObjectCloud:
    """Return an elongated cloud of one of three shapes; occluded ones are cut at one end."""
    rng = np.random.default_rng(seed)
    scale = [(0.12, 0.04, 0.02), (0.08, 0.06, 0.03), (0.16, 0.03, 0.03)][kind]
    local = rng.uniform(-1, 1, (n, 3)) * scale
    if kind == 1:
        local[:, 0] = rng.gamma(2.0, 0.03, n)
    boundary = np.zeros(n, dtype=bool)
    if occluded:
        cut = np.quantile(local[:, 0], rng.uniform(0.5, 0.8))
        local = local[local[:, 0] < cut]
        boundary = local[:, 0] > cut - 0.01
    pts = local @ Rotation.random(random_state=seed).as_matrix().T + [0.0, 0.0, 0.9]
    return ObjectCloud(pts, boundary=boundary, occluded=occluded)


@pytest.fixture(scope="module")
def fitted():
    X = [_cloud(k, 10 * s + k, occluded=s % 2 == 1) for s in range(12) for k in range(3)]
    y = [k for _ in range(12) for k in range(3)]
    pipe = slicing_pipeline(
        image__n_slices=8,
        library__estimator=LogisticRegression(max_iter=500),
        library__calibration_fraction=0.25,
        library__refit=False,  # models on which the rules answer these clouds differently
    )
    pipe.fit(X, y)
    tests = [_cloud(k, 1000 + 10 * s + k, occluded=s % 3 != 0) for s in range(8) for k in range(3)]
    truth = np.array([k for _ in range(8) for k in range(3)])
    return pipe, tests, truth


@pytest.mark.parametrize("slice_rule", ["upward", "occlusion", "full"])
@pytest.mark.parametrize("end", ["last", "both"])
@pytest.mark.parametrize("combine", ["max", "mean"])
def test_replay_answers_as_the_library(fitted, slice_rule, end, combine):
    pipe, X, y = fitted
    table = consultation_table(pipe, X, y)
    params = {"library__slice_rule": slice_rule, "library__combine": combine}
    pipe.set_params(**params, normalize__occluded_end=end)
    try:
        want = pipe.predict(X)
        conf = pipe[-1].predict_confidence(pipe[:-1].transform(X))
    finally:
        pipe.set_params(
            library__slice_rule="upward", library__combine="mean", normalize__occluded_end="both"
        )
    got, got_conf = table.decide(slice_rule, end, combine)
    assert np.array_equal(got, want)
    np.testing.assert_allclose(got_conf, conf, rtol=0, atol=1e-12)
    assert abs(table.temperature - 1.0) > 0.01  # the replay tempers as the library does
    # the rules differ on these clouds, so the replay is tested on each
    assert not np.array_equal(table.decide("upward")[0], table.decide("occlusion")[0])
    assert not np.array_equal(table.decide("upward")[0], table.decide("upward", "both", "max")[0])


def test_table_holds_every_model_and_the_pipeline_is_restored(fitted):
    pipe, X, y = fitted
    pipe.set_params(normalize__occluded_end="last")
    try:
        table = consultation_table(pipe, X, y, hidden=np.linspace(0, 1, len(X)))
        assert pipe.named_steps["normalize"].occluded_end == "last"
        assert np.array_equal(table.answer, pipe.predict(X))  # the pipeline's own answers
    finally:
        pipe.set_params(normalize__occluded_end="both")
    K = pipe[-1].n_slices_
    assert table.probabilities.shape == (len(X), 2, K, 3)
    occluded = np.array([c.occluded for c in X])
    assert np.array_equal(table.occluded, occluded)
    # a turned view exactly where the cloud is flagged occluded
    assert np.array_equal(np.isfinite(table.probabilities[:, 1]).all(axis=(1, 2)), occluded)
    assert (table.observed[occluded] >= 1).all()
    assert (table.observed[~occluded, 1] == 0).all()
    np.testing.assert_allclose(table.probabilities[:, 0].sum(axis=2), 1.0)
    # the model of K slices as normalised is what an unoccluded cloud consults
    lib = pipe[-1]
    batch = pipe[:-1].transform(X)
    full = lib.estimators_[("all", K)].predict_proba(lib._reduce(batch)[0])
    np.testing.assert_allclose(table.probabilities[:, 0, K - 1], full, rtol=0, atol=1e-12)


def test_rows_say_which_models_are_right():
    P = np.zeros((2, 2, 3, 2))
    P[..., 0] = 0.8  # every model answers class "a" ...
    P[..., 1] = 0.2
    P[0, 0, 2] = [0.1, 0.9]  # ... but cloud 0's 3-slice model answers "b"
    P[1, 1] = np.nan  # cloud 1 is not occluded
    table = ConsultationTable(
        classes=np.array(["a", "b"]),
        probabilities=P,
        observed=np.array([[2, 1], [3, 0]]),
        occluded=np.array([True, False]),
        size_pvalues=np.ones((2, 2)),
        size_check=0.01,
        temperature=1.0,
        answer=np.array(["b", "a"]),
        confidence=np.array([0.9, 0.8]),
        y=np.array(["a", "b"]),
        hidden=np.array([0.4, 0.0]),
    )
    r0, r1 = table.rows()
    assert (r0["right"], r0["right_slices"], r0["right_slices_turned"]) == (False, "1 2", "1 2 3")
    assert (r0["right_more"], r0["right_fewer"], r0["right_turned"]) == (False, True, True)
    assert (r1["right_slices"], r1["right_slices_turned"], r1["none_right"]) == ("-", "-", True)
    # upward from 2 slices: the 3-slice model is the most confident ("b"); the mean of the
    # 2- and 3-slice models still favours "b", the mean of all three "a"
    assert table.decide("upward", "last", "max")[0].tolist() == ["b", "a"]
    assert table.decide("upward", "last", "mean")[0].tolist() == ["b", "a"]
    assert table.decide("all", "last", "mean")[0].tolist() == ["a", "a"]
    assert table.decide("occlusion", "last", "max")[0].tolist() == ["a", "a"]
    # the turned view (every model "a" at 0.8) is consulted only below its threshold
    assert table.decide("upward", "both", "max")[0].tolist() == ["b", "a"]
    assert table.decide("upward", "both", "mean")[0].tolist() == ["a", "a"]
    assert table.decide()[0].tolist() == ["a", "a"]  # the library's defaults
    assert table.decide("upward", "both", "mean", turn_below=0.5)[0].tolist() == ["b", "a"]
    assert table.decide("upward", "both", "mean", turn_max_observed=2)[0].tolist() == ["a", "a"]
    # the size check keeps only "a" for cloud 0: "max" takes the 3-slice model and keeps its
    # 0.1 for "a"; "max-kept" takes the model most confident about a kept class
    table.size_pvalues = np.array([[1.0, 0.0], [1.0, 1.0]])
    answer, confidence = table.decide("upward", "last", "max")
    assert answer.tolist() == ["a", "a"]
    np.testing.assert_allclose(confidence, [0.1, 0.8])
    answer, confidence = table.decide("upward", "last", "max-kept")
    assert answer.tolist() == ["a", "a"]
    np.testing.assert_allclose(confidence, [0.8, 0.8])
    with pytest.raises(ValueError, match="slice_rule"):
        table.decide("observed")


def test_default_rule_is_the_same_in_chunks_with_workers_and_after_pickling(fitted):
    import pickle

    pipe, X, _ = fitted
    assert pipe.named_steps["normalize"].occluded_end == "both"
    assert pipe[-1].combine == "mean"
    whole = pipe.predict_proba(X)
    halves = np.vstack([pipe.predict_proba(X[:10]), pipe.predict_proba(X[10:])])
    # (a logistic regression's products round by batch: equal to ulps, not to the bit)
    np.testing.assert_allclose(halves, whole, rtol=0, atol=1e-12)
    again = pickle.loads(pickle.dumps(pipe))
    again.set_params(normalize__n_jobs=2, slice__n_jobs=2, persistence__n_jobs=2, image__n_jobs=2)
    np.testing.assert_allclose(again.predict_proba(X), whole, rtol=0, atol=1e-12)
    # the occluded clouds are answered by the mean of both orientations' models, others not
    occluded = np.array([c.occluded for c in X])
    last = pipe[-1].predict_proba(pipe[:-1].transform(X))
    pipe.set_params(normalize__occluded_end="last")
    try:
        alone = pipe.predict_proba(X)
    finally:
        pipe.set_params(normalize__occluded_end="both")
    np.testing.assert_array_equal(last, whole)
    np.testing.assert_allclose(alone[~occluded], whole[~occluded], rtol=0, atol=1e-12)
    assert not np.allclose(alone[occluded], whole[occluded])
