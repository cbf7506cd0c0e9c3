"""The one conversion of a ``random_state`` argument into numpy random numbers."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

__all__ = ["as_generator", "seed_entropy"]


def as_generator(random_state: Any) -> np.random.Generator:
    """Return a numpy Generator from None, an int, a SeedSequence, a Generator or a RandomState.

    A Generator is returned as it is (its stream goes on); a RandomState seeds
    a new Generator with one draw; None gives fresh entropy.

    Examples
    --------
    >>> from skslice._random import as_generator
    >>> float(as_generator(0).random()) == float(as_generator(0).random())
    True
    """
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(0, 2**32 - 1, dtype=np.uint64))
    if random_state is None or isinstance(
        random_state, (numbers.Integral, np.random.SeedSequence)
    ):
        return np.random.default_rng(random_state)
    raise TypeError(
        f"random_state must be None, an int, a SeedSequence or a numpy Generator, "
        f"got {random_state!r}"
    )


def seed_entropy(random_state: Any) -> int:
    """Return a non-negative integer seed from a ``random_state`` (as :func:`as_generator` takes).

    An int is taken as it is (it must be >= 0); a Generator or RandomState
    gives one draw; None gives fresh entropy. Seeds of independent streams
    (``np.random.SeedSequence([entropy, i, j])``) derive from it.

    Examples
    --------
    >>> from skslice._random import seed_entropy
    >>> seed_entropy(7)
    7
    """
    if random_state is None:
        return int(np.random.SeedSequence().entropy)
    if isinstance(random_state, numbers.Integral) and not isinstance(random_state, bool):
        if random_state < 0:
            raise ValueError(f"random_state must be >= 0, got {random_state}")
        return int(random_state)
    if isinstance(random_state, np.random.Generator):
        return int(random_state.integers(0, 2**63 - 1))
    if isinstance(random_state, np.random.RandomState):
        return int(random_state.randint(0, 2**31 - 1))
    raise TypeError(
        f"random_state must be None, an int, a numpy Generator or RandomState, "
        f"got {random_state!r}"
    )
