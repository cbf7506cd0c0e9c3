"""PointNet, DGCNN and SimpleView, written from the papers, at small CPU-friendly widths.

- PointNet (Qi et al., CVPR 2017): an input transform network predicting a 3x3
  matrix, a shared per-point MLP, a symmetric max pool, a fully connected head.
  The feature transform (64x64) and its orthogonality penalty are left out
  (the paper reports they add little for classification).
- DGCNN (Wang et al., ACM TOG 2019): EdgeConv layers; each builds a k-nearest
  neighbour graph in the current feature space (dynamic graph), forms edge
  features ``[x_i, x_j - x_i]``, applies a shared MLP and takes the max over
  the k neighbours; the layer outputs are concatenated, lifted by a shared
  linear layer and pooled with max and mean.
- SimpleView (Goyal et al., ICML 2021): six orthogonal depth projections of
  the (normalised) cloud, along +-x, +-y, +-z, each a small image whose pixel
  holds the nearest point's closeness to the viewer; one ResNet shared by the
  six views; the six feature vectors are concatenated and classified.

Widths are smaller than the papers' (see each class) so that training fits on
two CPU cores.
"""

from __future__ import annotations

import itertools

import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["DGCNN", "MODELS", "PointNet", "SimpleView", "depth_projections"]


def _mlp1d(widths: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in itertools.pairwise(widths):
        layers += [nn.Conv1d(a, b, 1, bias=False), nn.BatchNorm1d(b), nn.ReLU()]
    return nn.Sequential(*layers)


def _head(width: int, n_classes: int, dropout: float = 0.5) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(width, 128, bias=False),
        nn.BatchNorm1d(128),
        nn.ReLU(),
        nn.Dropout(dropout),
        nn.Linear(128, n_classes),
    )


class PointNet(nn.Module):
    """PointNet classifier; input (batch, n_points, 3), output logits.

    Per-point MLP 64-64-128-256 (paper: 64-64-64-128-1024), head 128 (paper
    512-256), input T-net 64-128-256 (paper 64-128-1024).
    """

    def __init__(self, n_classes: int):
        super().__init__()
        self.tnet = _mlp1d([3, 64, 128, 256])
        self.tnet_fc = nn.Sequential(nn.Linear(256, 128), nn.ReLU(), nn.Linear(128, 9))
        nn.init.zeros_(self.tnet_fc[-1].weight)
        nn.init.zeros_(self.tnet_fc[-1].bias)  # starts as the identity
        self.features = _mlp1d([3, 64, 64, 128, 256])
        self.head = _head(256, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.transpose(1, 2)  # (b, 3, n)
        t = self.tnet(x).amax(dim=2)
        T = self.tnet_fc(t).view(-1, 3, 3) + torch.eye(3, device=x.device)
        x = torch.bmm(T, x)
        return self.head(self.features(x).amax(dim=2))


def _knn(x: torch.Tensor, k: int) -> torch.Tensor:
    """Return indices (b, n, k) of the k nearest neighbours (itself included) of x (b, c, n)."""
    sq = (x * x).sum(dim=1)
    d = sq[:, :, None] - 2 * torch.bmm(x.transpose(1, 2), x) + sq[:, None, :]
    return d.topk(k, dim=2, largest=False).indices


def _gather(f: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Neighbour values (b, c, n, k) of per-point values f (b, c, n) at indices idx (b, n, k)."""
    b, c, n = f.shape
    k = idx.shape[2]
    flat = idx.reshape(b, 1, n * k).expand(b, c, n * k)
    return f.gather(2, flat).view(b, c, n, k)


class _EdgeConv(nn.Module):
    """EdgeConv with one linear layer on the edge features ``[x_i, x_j - x_i]``.

    ``W [x_i, x_j - x_i] = (W_1 - W_2) x_i + W_2 x_j``, so the layer is computed
    per point first and only gathered over the neighbours afterwards (the same
    function, far fewer operations), then batch-normalised, LeakyReLU, max over k.
    """

    def __init__(self, c_in: int, c_out: int, k: int):
        super().__init__()
        self.k = k
        self.centre = nn.Conv1d(c_in, c_out, 1, bias=False)  # W_1 - W_2
        self.neighbour = nn.Conv1d(c_in, c_out, 1, bias=False)  # W_2
        self.bn = nn.BatchNorm2d(c_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        idx = _knn(x, self.k)
        e = self.centre(x)[:, :, :, None] + _gather(self.neighbour(x), idx)
        return F.leaky_relu(self.bn(e), 0.2).amax(dim=3)


class DGCNN(nn.Module):
    """DGCNN classifier; input (batch, n_points, 3), output logits.

    EdgeConv widths 32-32-64-128 (paper 64-64-128-256), k = 16 (paper 20),
    lifting layer 256 (paper 1024), head 128 (paper 512-256).
    """

    def __init__(self, n_classes: int, k: int = 16):
        super().__init__()
        widths = [3, 32, 32, 64, 128]
        self.convs = nn.ModuleList(_EdgeConv(a, b, k) for a, b in itertools.pairwise(widths))
        self.lift = nn.Sequential(
            nn.Conv1d(sum(widths[1:]), 256, 1, bias=False),
            nn.BatchNorm1d(256),
            nn.LeakyReLU(0.2),
        )
        self.head = _head(512, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.transpose(1, 2)
        outs = []
        for conv in self.convs:
            x = conv(x)
            outs.append(x)
        x = self.lift(torch.cat(outs, dim=1))
        return self.head(torch.cat([x.amax(dim=2), x.mean(dim=2)], dim=1))


def depth_projections(points: torch.Tensor, size: int = 32) -> torch.Tensor:
    """Six orthogonal depth images (b, 6, size, size) of clouds (b, n, 3) inside the unit sphere.

    View ``2a + s`` looks along axis ``a`` from its positive (s = 0) or
    negative (s = 1) side; a pixel holds ``(1 + closeness) / 2 + 0.1`` of the
    point nearest the viewer (closeness = the signed coordinate along the
    viewing axis, in [-1, 1]) and 0 where no point falls.
    """
    b, _n, _ = points.shape
    p = points.clamp(-1.0, 1.0)
    pix = ((p + 1) / 2 * (size - 1)).round().long()  # (b, n, 3)
    images = []
    for a in range(3):
        u, v = [i for i in range(3) if i != a]
        flat = pix[:, :, u] * size + pix[:, :, v]
        for sign in (1.0, -1.0):
            val = (1 + sign * p[:, :, a]) / 2 + 0.1
            img = torch.zeros(b, size * size, dtype=p.dtype, device=p.device)
            img = img.scatter_reduce(1, flat, val, reduce="amax", include_self=True)
            images.append(img.view(b, size, size))
    return torch.stack(images, dim=1)


class _Block(nn.Module):
    def __init__(self, c_in: int, c_out: int, stride: int):
        super().__init__()
        self.c1 = nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False)
        self.b1 = nn.BatchNorm2d(c_out)
        self.c2 = nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False)
        self.b2 = nn.BatchNorm2d(c_out)
        self.skip = (
            nn.Identity()
            if stride == 1 and c_in == c_out
            else nn.Sequential(
                nn.Conv2d(c_in, c_out, 1, stride, bias=False), nn.BatchNorm2d(c_out)
            )
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.b1(self.c1(x)))
        return F.relu(self.b2(self.c2(y)) + self.skip(x))


class SimpleView(nn.Module):
    """SimpleView classifier; input (batch, n_points, 3), output logits.

    Six 32x32 projections (paper 128x128) into one shared ResNet of three
    stages of one basic block each, 16-32-64 channels (paper: ResNet-18 with
    its width halved), features of the six views concatenated (6 x 64), head 128.
    """

    def __init__(self, n_classes: int, size: int = 32):
        super().__init__()
        self.size = size
        self.stem = nn.Sequential(
            nn.Conv2d(1, 16, 3, 1, 1, bias=False), nn.BatchNorm2d(16), nn.ReLU()
        )
        self.stages = nn.Sequential(_Block(16, 16, 1), _Block(16, 32, 2), _Block(32, 64, 2))
        self.head = _head(6 * 64, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        img = depth_projections(x, self.size)  # (b, 6, s, s)
        b = img.shape[0]
        f = self.stages(self.stem(img.view(b * 6, 1, self.size, self.size)))
        f = f.mean(dim=(2, 3)).view(b, 6 * 64)
        return self.head(f)


#: The baselines by name.
MODELS = {"PointNet": PointNet, "DGCNN": DGCNN, "SimpleView": SimpleView}
