"""Deep point-cloud baselines (PointNet, DGCNN, SimpleView) on skslice's data.

Run ``python -m benchmarks.baselines.run [--quick]`` from the repository root
(needs the ``baselines`` extra: ``pip install -e .[baselines]``, i.e. torch).
"""
