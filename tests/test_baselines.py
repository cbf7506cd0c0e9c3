"""The deep baselines' comparison (benchmarks/baselines), run end to end in its --quick form.

Needs torch (the ``baselines`` extra): skipped without it.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from _shared import OCID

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


def test_quick_run_writes_the_comparison(tmp_path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(REPO))
    from benchmarks.baselines import run

    out = tmp_path / "baselines.md"
    args = ["--quick", "--out", str(out)]
    if not (OCID / "annotations.tsv").is_file():
        args.append("--no-ocid")
    assert run.main(args) == 0
    text = out.read_text()
    assert "(quick configuration)" in text and '"preset": "quick"' in text
    # columns: held-out, held-out occluded, cluttered scenes, OCID, 2 training times, ms/object
    rows = _rows(text, 7)
    assert sorted(rows) == METHODS
    for cells in rows.values():
        acc, n = _acc(cells[0])
        # 4 objects x viewpoint_grid(60, 60, offset=(10, 10)) = 4 x 18 held-out views
        assert n == 72 and 0 <= acc <= 100
        assert _acc(cells[1])[1] == 72
        assert float(cells[4]) >= 0 and float(cells[6]) > 0  # training s, ms/object
    # every method saw the same scene objects, and the bins add up to them
    n_scenes = {_acc(c[2])[1] for c in rows.values()}
    assert len(n_scenes) == 1 and n_scenes.pop() > 40
    by_hidden = _rows(text, 4)
    assert sorted(by_hidden) == METHODS
    for method, cells in by_hidden.items():
        counts = [0 if c == "-" else _acc(c)[1] for c in cells]
        assert sum(counts) == _acc(rows[method][2])[1], (method, cells)
    assert "## Cluttered scenes by hidden fraction" in text
    # the library on clean held-out views of four distinct objects: far above chance
    assert _acc(rows["skslice library"][0])[0] > 60
    # PointNet's 8 epochs teach it something (25 % is chance; 86 % measured)
    assert _acc(rows["PointNet"][0])[0] > 40
    if (OCID / "annotations.tsv").is_file():
        assert all(_acc(c[3])[1] == 22 for c in rows.values())
    assert '"epochs": {' in text and '"DGCNN": 2' in text
    # the same tables on stdout
    printed = capsys.readouterr().out
    assert "| skslice library |" in printed and "50-100 % hidden" in printed
