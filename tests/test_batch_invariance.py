"""A cloud's descriptor does not depend on the batch: alone, in any batch, group or chunk.

The descriptor stages work on many clouds at once (the normaliser and the
slicer in groups of points, the images grouped by diagram size); every per-cloud
sum is exact and every other step is element by element or one matrix product
of a shape fixed by the diagram itself, so a cloud gets the same bits wherever
it falls. The library's trees split on thresholds, so a few ulps would change
answers (see test_pipeline).
"""

from __future__ import annotations

import joblib
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skslice import ObjectCloud, _normalize, _slicing, slicing_pipeline, transform_in_chunks
from skslice._images import images_of, pixel_edges


def _clouds(n: int = 24, seed: int = 0) -> list[ObjectCloud]:
    """Skewed boxes of very different sizes (20 to 6,000 points), some occluded, some mirrored."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        k = int(rng.choice([20, 300, 2500, 6000]))
        local = rng.gamma(2.0, 1.0, size=(k, 3)) * rng.uniform(0.005, 0.05, size=3)
        R = Rotation.random(random_state=seed + i).as_matrix()
        pts = local @ R.T + [rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), 1.0]
        boundary = None
        if i % 3 == 0:  # an occluded view: the points at one end are on the boundary
            s = pts @ R[:, 0]
            boundary = s > np.quantile(s, 0.9)
        out.append(ObjectCloud(pts, boundary=boundary, mirror=i % 4))
    return out


CLOUDS = _clouds()


@pytest.fixture(scope="module")
def featurizer():
    return slicing_pipeline(normalize__scale=1.5)[:-1].fit(CLOUDS)


def _features(featurizer, clouds) -> np.ndarray:
    return np.asarray(featurizer.transform(clouds))


def test_alone_in_a_batch_and_in_another_order(featurizer):
    batch = _features(featurizer, CLOUDS)
    assert batch.shape[0] == len(CLOUDS)
    assert np.isfinite(batch).all()
    for i, c in enumerate(CLOUDS):
        np.testing.assert_array_equal(_features(featurizer, [c])[0], batch[i])
    np.testing.assert_array_equal(_features(featurizer, CLOUDS[::-1])[::-1], batch)
    mixed = CLOUDS[5:9] + _clouds(6, seed=7) + CLOUDS[:5]
    np.testing.assert_array_equal(_features(featurizer, mixed)[10:], batch[:5])


@pytest.mark.parametrize("group_points", [1, 4000, 1 << 20])
def test_any_group_size(featurizer, monkeypatch, group_points):
    batch = _features(featurizer, CLOUDS)
    monkeypatch.setattr(_normalize, "GROUP_POINTS", group_points)
    monkeypatch.setattr(_slicing, "GROUP_POINTS", group_points)
    np.testing.assert_array_equal(_features(featurizer, CLOUDS), batch)
    # the normalised records too: points, transform, camera and view information
    ref = _normalize.normalize_clouds(CLOUDS[:1])[0]
    got = _normalize.normalize_clouds(CLOUDS)[0]
    for name in ("points", "transform", "camera", "box_extent"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
    assert got.viewed_face == ref.viewed_face


@pytest.mark.parametrize("min_chunk", [1, 3, 7])
def test_any_chunk_size(featurizer, min_chunk):
    batch = _features(featurizer, CLOUDS)
    with joblib.parallel_config(backend="threading"):
        chunked = transform_in_chunks(featurizer, CLOUDS, n_jobs=2, min_chunk=min_chunk)
        per_step = slicing_pipeline(normalize__scale=1.5, n_jobs=2)[:-1].fit(CLOUDS)
        steps = np.asarray(per_step.transform(CLOUDS))
    np.testing.assert_array_equal(np.asarray(chunked), batch)
    np.testing.assert_array_equal(steps, batch)


def test_images_of_a_diagram_do_not_depend_on_the_others():
    rng = np.random.default_rng(3)
    edges = pixel_edges(0.0, 0.3, 0.01)

    def diagram(k):
        b = (rng.integers(0, 30, size=k) + 1) * 0.01
        return np.column_stack([b, b + rng.uniform(0.0, 0.2, size=k)])

    dgms = [diagram(int(k)) for k in rng.integers(0, 40, size=60)]
    together = images_of(dgms, edges, edges, 0.0063, lambda b, p: p)
    for i in range(0, 60, 5):
        alone = images_of([dgms[i]], edges, edges, 0.0063, lambda b, p: p)[0]
        np.testing.assert_array_equal(alone, together[i])
        assert (alone.sum() > 0) == (dgms[i].shape[0] > 0)
