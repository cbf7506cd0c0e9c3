"""Small helpers shared by the reports: accuracies, percentages, TSV files."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["accuracy", "percent", "write_tsv"]


def accuracy(correct: int, n: int) -> float | None:
    """``correct / n`` rounded to 4 decimals; None when ``n`` is 0."""
    return round(correct / n, 4) if n else None


def percent(x: float | None) -> str:
    """Return a share as ``" 86.4%"`` (6 characters), or ``"   -  "`` for None."""
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def _cell(v: Any) -> str:
    if isinstance(v, list):
        return ",".join(map(str, v))
    return "" if v is None else str(v)


def write_tsv(rows: list[dict], path: str | os.PathLike, empty_header: str = "") -> Path:
    r"""Write records as a tab-separated file: a header of their keys, one line each.

    Lists are written comma-separated and None as an empty cell. Without rows,
    the header is ``empty_header``.

    Examples
    --------
    >>> import os, tempfile
    >>> from skslice.evaluation import write_tsv
    >>> path = write_tsv([{"a": 1, "b": [2, 3]}, {"a": None, "b": []}],
    ...                  os.path.join(tempfile.mkdtemp(), "t.tsv"))
    >>> path.read_text().splitlines()
    ['a\tb', '1\t2,3', '\t']
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8") as fh:
        cols = list(rows[0]) if rows else [empty_header]
        fh.write("\t".join(cols) + "\n")
        for r in rows:
            fh.write("\t".join(_cell(r[c]) for c in cols) + "\n")
    return path
