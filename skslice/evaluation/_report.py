"""Small helpers shared by the reports: accuracies, percentages, TSV files."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["accuracy", "percent", "write_tsv"]


def accuracy(correct: int, n: int) -> float | None:
    """Return the share ``correct / n`` rounded to 4 decimals, or None when ``n`` is 0.

    Parameters
    ----------
    correct : int
        Number of correct answers.
    n : int
        Number of answers.

    Returns
    -------
    accuracy : float or None
        ``round(correct / n, 4)``, in [0, 1]; None for no answers (not 0: nothing was
        measured).

    Examples
    --------
    >>> from skslice.evaluation import accuracy
    >>> accuracy(2, 3), accuracy(0, 0)
    (0.6667, None)
    """
    return round(correct / n, 4) if n else None


def percent(x: float | None) -> str:
    """Return a share as ``" 86.4%"`` (6 characters), or ``"   -  "`` for None.

    Parameters
    ----------
    x : float or None
        A share in [0, 1] (e.g. from :func:`accuracy`), or None when nothing was measured.

    Returns
    -------
    text : str
        ``100 * x`` with one decimal and a percent sign, right-aligned in 6 characters so
        that the columns of a table line up.

    Examples
    --------
    >>> from skslice.evaluation import percent
    >>> percent(0.8642), percent(1.0), percent(None)
    (' 86.4%', '100.0%', '   -  ')
    """
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def _cell(v: Any) -> str:
    if isinstance(v, list):
        return ",".join(map(str, v))
    return "" if v is None else str(v)


def write_tsv(rows: list[dict], path: str | os.PathLike, empty_header: str = "") -> Path:
    r"""Write records as a tab-separated file: a header of their keys, one line each.

    Lists are written comma-separated and None as an empty cell. Without rows,
    the header is ``empty_header``.

    Parameters
    ----------
    rows : list of dict
        The records; the keys of the first one are the columns (in their order), and every
        record must have them.
    path : path
        The file to write (replaced if it exists); missing parent folders are created.
    empty_header : str, default=""
        The header line written when ``rows`` is empty.

    Returns
    -------
    path : pathlib.Path
        ``path`` as a path.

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
