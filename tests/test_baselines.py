"""The deep baselines' comparison (benchmarks/baselines), run end to end in its --quick form.

Needs torch (the ``baselines`` extra): skipped without it.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
OCID = REPO.parent / "shared" / "data" / "ocid"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        importlib.util.find_spec("torch") is None,
        reason="torch is not installed (pip install -e .[baselines])",
    ),
]


def _rows(text: str) -> dict:
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and cells[0] in ("PointNet", "DGCNN", "SimpleView",
                                            "skslice library"):
            rows[cells[0]] = cells[1:]
    return rows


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
    rows = _rows(text)
    assert sorted(rows) == ["DGCNN", "PointNet", "SimpleView", "skslice library"]
    for method, cells in rows.items():
        clean = re.match(r"([\d.]+) % \(n=(\d+)\)", cells[0])
        assert clean, (method, cells)
        # 4 objects x viewpoint_grid(60, 60, offset=(10, 10)) = 4 x 18 held-out views
        assert int(clean.group(2)) == 72
        assert 0 <= float(clean.group(1)) <= 100
        assert float(cells[3]) >= 0 and float(cells[5]) > 0  # training s, ms/object
    # the library on clean held-out views of four distinct objects: far above chance
    assert float(rows["skslice library"][0].split()[0]) > 60
    if (OCID / "annotations.tsv").is_file():
        assert all(re.match(r"[\d.]+ % \(n=\d+\)", c[2]) for c in rows.values())
    # the same table on stdout
    assert "| skslice library |" in capsys.readouterr().out
