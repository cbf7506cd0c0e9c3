"""The deep baselines' comparison (benchmarks/baselines), end to end on a tiny configuration.

Needs torch (the ``baselines`` extra): skipped without it.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from _shared import OCID

from skslice import viewpoint_grid

REPO = Path(__file__).resolve().parents[1]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        importlib.util.find_spec("torch") is None,
        reason="torch is not installed (pip install -e .[baselines])",
    ),
]


METHODS = ["DGCNN", "PointNet", "SimpleView", "skslice library"]
CELL = re.compile(r"([\d.]+) % \(n=(\d+)\)")


def _rows(text: str, n_cells: int) -> dict:
    """Rows of the Markdown tables with ``n_cells`` cells after the method's name."""
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == n_cells + 1 and cells[0] in METHODS:
            rows[cells[0]] = cells[1:]
    return rows


def _acc(cell: str) -> tuple[float, int]:
    m = CELL.fullmatch(cell)
    assert m, cell
    return float(m.group(1)), int(m.group(2))


def test_a_tiny_run_writes_the_comparison(tmp_path, capsys, monkeypatch):
    """Check the comparison's plumbing on a tiny configuration.

    The measurement itself is ``python -m benchmarks.baselines.run --quick``, or the full run.
    """
    monkeypatch.syspath_prepend(str(REPO))
    from benchmarks.baselines import run

    out = tmp_path / "baselines.md"
    args = [
        "--quick",
        "--objects",
        "2",
        "--step",
        "90",
        "--test-step",
        "120",
        "--scenes",
        "3",
        "--epochs",
        "1",
        "--ocid-step",
        "90",
        "--out",
        str(out),
    ]
    args += ["--ocid-root", str(OCID)] if (OCID / "annotations.tsv").is_file() else ["--no-ocid"]
    assert run.main(args) == 0
    text = out.read_text()
    assert "(quick configuration)" in text
    assert '"preset": "quick"' in text
    # columns: held-out, held-out occluded, cluttered scenes, OCID, 2 training times, ms/object
    rows = _rows(text, 7)
    assert sorted(rows) == METHODS
    n_views = 2 * len(viewpoint_grid(120, 120, offset=(10, 10)))  # held-out views, 2 objects
    for cells in rows.values():
        acc, n = _acc(cells[0])
        assert n == n_views
        assert 0 <= acc <= 100
        assert _acc(cells[1])[1] == n_views
        assert float(cells[4]) >= 0
        assert float(cells[6]) > 0
    # every method saw the same scene objects, and the bins add up to them
    n_scenes = {_acc(c[2])[1] for c in rows.values()}
    assert len(n_scenes) == 1
    assert n_scenes.pop() > 0
    by_hidden = _rows(text, 4)
    assert sorted(by_hidden) == METHODS
    for method, cells in by_hidden.items():
        counts = [0 if c == "-" else _acc(c)[1] for c in cells]
        assert sum(counts) == _acc(rows[method][2])[1], (method, cells)
    if (OCID / "annotations.tsv").is_file():
        # every annotated instance with a mesh of the sequences of two or more such objects
        assert len({_acc(c[3])[1] for c in rows.values()}) == 1
    assert '"epochs": {' in text
    printed = capsys.readouterr().out
    assert "| skslice library |" in printed
    assert "50-100 % hidden" in printed
