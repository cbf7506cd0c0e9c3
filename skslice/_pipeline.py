"""The whole method as one scikit-learn Pipeline."""

from __future__ import annotations

from sklearn.pipeline import Pipeline

from ._images import PersistenceImager
from ._library import ObjectUnityLibrary
from ._normalize import ViewNormalizer
from ._persistence import SlicePersistence
from ._slicing import Slicer

__all__ = ["slicing_pipeline"]

STEPS = ("normalize", "slice", "persistence", "image", "library")


def slicing_pipeline(*, n_jobs: int | None = None, memory=None, **params) -> Pipeline:
    """Return the method as a :class:`~sklearn.pipeline.Pipeline` from clouds to labels.

    Steps: ``normalize`` (:class:`ViewNormalizer`), ``slice`` (:class:`Slicer`),
    ``persistence`` (:class:`SlicePersistence`), ``image``
    (:class:`PersistenceImager`) and ``library`` (:class:`ObjectUnityLibrary`).

    Parameters
    ----------
    n_jobs : int, default=None
        Set on every step.
    memory : str or joblib.Memory, default=None
        Passed to the Pipeline (caches the fitted transformers, useful in a
        grid search over the library's parameters).
    **params
        Step parameters in Pipeline syntax, e.g. ``slice__thickness=0.05`` or
        ``library__estimator=LogisticRegression()``.

    Returns
    -------
    pipeline : Pipeline
        The five steps, unfitted: ``fit(clouds, names)`` with a list of
        :class:`ObjectCloud` and their object names trains it, ``predict(clouds)``
        returns object names.

    Examples
    --------
    >>> from skslice import slicing_pipeline
    >>> pipe = slicing_pipeline(slice__thickness=0.05)
    >>> [name for name, _ in pipe.steps]
    ['normalize', 'slice', 'persistence', 'image', 'library']
    >>> pipe.get_params()["slice__thickness"]
    0.05
    """
    pipe = Pipeline(
        [
            ("normalize", ViewNormalizer(n_jobs=n_jobs)),
            ("slice", Slicer(n_jobs=n_jobs)),
            ("persistence", SlicePersistence(n_jobs=n_jobs)),
            ("image", PersistenceImager(n_jobs=n_jobs)),
            ("library", ObjectUnityLibrary(n_jobs=n_jobs)),
        ],
        memory=memory,
    )
    unknown = sorted(k for k in params if k.split("__", 1)[0] not in STEPS or "__" not in k)
    if unknown:
        raise ValueError(
            f"unknown pipeline parameters {unknown}; use step__parameter with a step among "
            f"{list(STEPS)}"
        )
    return pipe.set_params(**params)
