"""Pipeline parameters written as text: ``step__name=value``, as the command line gives them."""

from __future__ import annotations

import ast
from collections.abc import Iterable
from typing import Any

__all__ = ["parse_pipeline_params"]


def _value(text: str) -> Any:
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_pipeline_params(items: Iterable[str], **params: Any) -> dict:
    """Return :func:`skslice.slicing_pipeline` parameters from ``step__name=value`` strings.

    Each value is read as a Python literal (``0.05``, ``True``, ``(1, 2)``, ``None``), else
    kept as a string. The parameters are checked by building the pipeline, so that an unknown
    name or an invalid value fails here, before any work.

    Parameters
    ----------
    items : iterable of str
        ``step__name=value`` strings.
    **params
        Parameters already known (e.g. ``slice__thickness=0.05``); ``items`` override them.

    Returns
    -------
    params : dict
        The parameters, for :class:`TrainingConfig`'s ``pipeline_params``.

    Raises
    ------
    ValueError
        For an item without ``=``, or a parameter that the pipeline does not take.

    Examples
    --------
    >>> from skslice.training import parse_pipeline_params
    >>> parse_pipeline_params(["library__area_tolerance=0.3", "slice__thickness=0.05"])
    {'library__area_tolerance': 0.3, 'slice__thickness': 0.05}
    """
    out = dict(params)
    for item in items:
        if "=" not in item:
            raise ValueError(f"--param {item!r}: expected step__name=value")
        key, value = item.split("=", 1)
        out[key.strip()] = _value(value.strip())
    if out:
        from .._pipeline import slicing_pipeline

        slicing_pipeline(**out)
    return out
