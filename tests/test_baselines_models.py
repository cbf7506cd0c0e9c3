"""The deep baselines' building blocks (benchmarks/baselines): inputs, layers, invariances.

Needs torch (the ``baselines`` extra): skipped without it.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("torch") is None,
    reason="torch is not installed (pip install -e .[baselines])",
)


@pytest.fixture(scope="module")
def bl():
    import sys

    sys.path.insert(0, str(REPO))
    try:
        import torch

        from benchmarks.baselines import data, models

        torch.manual_seed(0)
        yield type("BL", (), {"data": data, "models": models, "torch": torch})
    finally:
        sys.path.remove(str(REPO))


def test_to_arrays_centres_scales_and_mirrors(bl):
    from skslice import ObjectCloud

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(500, 3)) * [0.05, 0.02, 0.01] + [0.1, -0.2, 1.0]
    clouds = [ObjectCloud(pts), ObjectCloud(pts, mirror=1), ObjectCloud(pts[:10], mirror=3)]
    arr = bl.data.to_arrays(clouds, 64, np.random.default_rng(1))
    assert arr.shape == (3, 64, 3)
    assert arr.dtype == np.float32
    np.testing.assert_allclose(arr.mean(axis=1), 0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(arr, axis=2).max(axis=1), 1, rtol=1e-6)
    # the mirror of the record is applied: x negated (1), x and y negated (3)
    np.testing.assert_array_equal(bl.data.mirrored_points(clouds[1]), pts * [-1, 1, 1])
    np.testing.assert_array_equal(bl.data.mirrored_points(clouds[2]), pts[:10] * [-1, -1, 1])
    # 64 points from 10: drawn with replacement, so at most 10 distinct ones
    assert len(np.unique(np.round(arr[2], 5), axis=0)) <= 10
    # 64 points from 500: without replacement, all distinct
    assert len(np.unique(np.round(arr[0], 6), axis=0)) == 64
    with pytest.raises(ValueError, match="no points"):
        bl.data.to_arrays([np.zeros((0, 3))], 8, np.random.default_rng(0))


def test_knn_matches_brute_force(bl):
    torch = bl.torch
    x = torch.randn(2, 3, 40)
    idx = bl.models._knn(x, 5).numpy()
    for b in range(2):
        p = x[b].T.numpy()
        d = ((p[:, None] - p[None]) ** 2).sum(axis=2)
        want = np.argsort(d, axis=1)[:, :5]
        assert (idx[b, :, 0] == np.arange(40)).all()  # itself first
        np.testing.assert_array_equal(np.sort(idx[b], axis=1), np.sort(want, axis=1))


def test_edgeconv_equals_the_edge_feature_definition(bl):
    """W [x_i, x_j - x_i], max over the k neighbours, computed literally."""
    torch = bl.torch
    conv = bl.models._EdgeConv(4, 6, k=3).eval()
    bn = conv.bn
    with torch.no_grad():  # batch norm statistics and affine map that are not the identity
        bn.running_mean.uniform_(-1, 1)
        bn.running_var.uniform_(0.5, 2)
        bn.weight.uniform_(0.5, 2)
        bn.bias.uniform_(-1, 1)
    x = torch.randn(2, 4, 12)
    with torch.no_grad():
        got = conv(x)
        w2 = conv.neighbour.weight[:, :, 0]  # (6, 4)
        w1 = conv.centre.weight[:, :, 0] + w2
        scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
        idx = bl.models._knn(x, 3)
        want = torch.empty(2, 6, 12)
        for b in range(2):
            for i in range(12):
                xi = x[b, :, i]
                edges = torch.stack([w1 @ xi + w2 @ (x[b, :, j] - xi) for j in idx[b, i]], 1)
                e = (edges - bn.running_mean[:, None]) * scale[:, None] + bn.bias[:, None]
                want[b, :, i] = torch.nn.functional.leaky_relu(e, 0.2).amax(dim=1)
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)


def test_depth_projections(bl):
    torch = bl.torch
    # one point on +x, one on -y
    pts = torch.tensor([[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]])
    img = bl.models.depth_projections(pts, size=5)
    assert img.shape == (1, 6, 5, 5)
    # views along x: pixels indexed (y, z); the +x point at (2, 2), the -y point at (0, 2);
    # a pixel holds (1 + closeness) / 2 + 0.1, closeness = +-x towards the viewer
    assert img[0, 0, 2, 2] == pytest.approx(1.1)
    assert img[0, 0, 0, 2] == pytest.approx(0.6)
    assert img[0, 1, 2, 2] == pytest.approx(0.1)
    assert img[0, 1, 0, 2] == pytest.approx(0.6)
    # views along y: pixels indexed (x, z); the -y point at (2, 2) is nearest the -y viewer
    assert img[0, 2, 2, 2] == pytest.approx(0.1)
    assert img[0, 3, 2, 2] == pytest.approx(1.1)
    assert img[0, 3, 4, 2] == pytest.approx(0.6)
    # every other pixel is empty (0)
    assert int((img > 0).sum()) == 12
    # order of the points does not matter
    torch.testing.assert_close(bl.models.depth_projections(pts.flip(1), size=5), img)


@pytest.mark.parametrize("name", ["PointNet", "DGCNN", "SimpleView"])
def test_models_classify_and_ignore_point_order(bl, name):
    torch = bl.torch
    model = bl.models.MODELS[name](7).eval()
    x = torch.rand(3, 128, 3) * 2 - 1
    x = x / x.norm(dim=2).amax(dim=1)[:, None, None]
    with torch.no_grad():
        out = model(x)
        perm = model(x[:, torch.randperm(128)])
    assert out.shape == (3, 7)
    assert torch.isfinite(out).all()
    torch.testing.assert_close(perm, out, rtol=1e-4, atol=1e-4)
    # one step of training changes the output
    model.train()
    opt = torch.optim.SGD(model.parameters(), lr=0.1)
    loss = torch.nn.functional.cross_entropy(model(x), torch.tensor([0, 1, 2]))
    loss.backward()
    opt.step()
    model.eval()
    with torch.no_grad():
        assert not torch.allclose(model(x), out)
