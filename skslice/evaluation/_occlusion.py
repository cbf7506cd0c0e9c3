"""Every slice-count model's answer to every cloud, in both orientations: the occlusion table."""

from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ConsultationTable", "consultation_table"]


@dataclass(eq=False)
class ConsultationTable:
    """What every model of a library answers to each cloud, as normalised and turned.

    Made by :func:`consultation_table`. For an occluded cloud the library's
    prediction-side rules (``ObjectUnityLibrary(slice_rule=...)``,
    ``ViewNormalizer(occluded_end=...)``) choose among these answers; with
    the table a rule can be tried on many clouds without predicting again
    (:meth:`rows` lists, per cloud, which models would have been right).

    Parameters
    ----------
    classes : ndarray of shape (n_classes,)
        The library's classes.
    probabilities : ndarray of shape (n_samples, 2, n_slices, n_classes)
        The models' probability vectors, not tempered: ``[i, 0, k - 1]`` the
        model of ``k`` slices on cloud ``i`` as normalised, ``[i, 1, k - 1]``
        on its view turned half a turn (NaN for a cloud not flagged occluded,
        which has no turned view).
    observed : ndarray of shape (n_samples, 2)
        Observed slice counts (1 to ``n_slices``) as normalised and turned (0
        where there is no turned view).
    occluded : ndarray of shape (n_samples,)
        Whether the cloud is flagged occluded.
    size_pvalues : ndarray of shape (n_samples, n_classes)
        The size check's plausibility of each class (1 without a size check).
    size_check : float or None
        The library's ``size_check`` level.
    temperature : float
        The library's answer temperature (``temperature_``).
    answer : ndarray of shape (n_samples,)
        The pipeline's own answer (as its parameters were when the table was made).
    confidence : ndarray of shape (n_samples,)
        Its combined probability (:meth:`~skslice.ObjectUnityLibrary.predict_confidence`).
    y : ndarray of shape (n_samples,) or None
        True labels, when given.
    hidden : ndarray of shape (n_samples,) or None
        Hidden fractions, when given.
    extra : dict
        Anything else to keep with the table (e.g. the count of clouds not extracted).

    Examples
    --------
    >>> import numpy as np
    >>> from skslice.evaluation import ConsultationTable
    >>> P = np.full((1, 2, 2, 2), np.nan)
    >>> P[0, 0] = [[0.6, 0.4], [0.3, 0.7]]  # as normalised: 1 and 2 slices
    >>> P[0, 1] = [[0.8, 0.2], [0.9, 0.1]]  # turned
    >>> t = ConsultationTable(np.array(["a", "b"]), P, np.array([[1, 1]]), np.array([True]),
    ...                       np.ones((1, 2)), 0.01, 1.0, np.array(["b"]), np.array([0.7]),
    ...                       y=np.array(["a"]))
    >>> [t.decide("upward", "last", c)[0].item() for c in ("max", "mean")]
    ['b', 'b']
    >>> t.decide()[0].item()  # the defaults: both orientations, the mean of the models
    'a'
    >>> t.rows()[0]["right_slices"], t.rows()[0]["right_slices_turned"]
    ('1', '1 2')
    """

    classes: np.ndarray
    probabilities: np.ndarray
    observed: np.ndarray
    occluded: np.ndarray
    size_pvalues: np.ndarray
    size_check: float | None
    temperature: float
    answer: np.ndarray
    confidence: np.ndarray
    y: np.ndarray | None = None
    hidden: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.answer)

    @property
    def n_slices(self) -> int:
        """Slices of the descriptor (``K``)."""
        return int(self.probabilities.shape[2])

    def model_answers(self) -> np.ndarray:
        """Return, per cloud, orientation and slice count, the answer with the size check.

        Returns
        -------
        answers : ndarray of shape (n_samples, 2, n_slices)
            Class labels (None where there is no turned view): the most
            probable class the size check keeps (the most probable class
            when it keeps none), as the library answers from one model.
        """
        P = self.probabilities
        kept = self.size_pvalues >= self.size_check if self.size_check is not None else None
        out = np.full(P.shape[:3], None, dtype=object)
        for o in range(2):
            for k in range(P.shape[2]):
                p = P[:, o, k]
                have = np.isfinite(p).all(axis=1)
                c = p if kept is None else np.where(kept, p, 0.0)
                c = np.where((c.sum(axis=1) > 0)[:, None], c, p)
                top = np.argmax(np.nan_to_num(c, nan=-1.0), axis=1)
                out[have, o, k] = self.classes[top[have]]
        return out

    def decide(
        self,
        slice_rule: str = "upward",
        orientations: str = "both",
        combine: str = "mean",
        turn_below: float | None = None,
        turn_max_observed: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Answer every cloud again by a prediction-side rule, from the table alone.

        Clouds not flagged occluded consult the model of ``K`` slices (as the
        library does under every rule but "observed"). An occluded cloud
        consults the models ``slice_rule`` names, on the orientations
        ``orientations`` allows; ``combine`` makes one probability vector of
        them, which is tempered and size-checked as the library does.
        With the library's own settings (``slice_rule`` "upward", "occlusion"
        or "full", ``orientations`` "last" or "both" as
        ``ViewNormalizer(occluded_end=...)``, ``combine`` "max" or "mean" as
        ``ObjectUnityLibrary(combine=...)``) the answers are the library's;
        the defaults are the library's defaults.

        Parameters
        ----------
        slice_rule : {"upward", "occlusion", "full", "all"}, default="upward"
            Slice counts consulted for an occluded cloud, per orientation:
            from the observed count to ``K``; the observed count; ``K``; or
            every count.
        orientations : {"last", "both"}, default="both"
            Only the view as normalised, or also its turned view.
        combine : {"max", "max-kept", "mean", "log-mean"}, default="mean"
            "max": the vector of the model whose largest probability is
            highest (the first on a tie); "max-kept": the same with each
            model's largest probability among the classes the size check
            keeps (all where it keeps none); "mean": the mean of the vectors; "log-mean": their
            geometric mean, renormalised.
        turn_below : float, default=None
            With ``orientations="both"``: consult the turned view only when
            the answer from the view as normalised alone scores below this
            (the choosing model's largest probability, as ``combine`` judges
            it).
        turn_max_observed : int, default=None
            With ``orientations="both"``: consult the turned view only when
            the view as normalised shows at most this many slices.

        Returns
        -------
        answer : ndarray of shape (n_samples,)
            Class labels.
        confidence : ndarray of shape (n_samples,)
            Combined probabilities (0 when the size check keeps no class).
        """
        from .._library import _temper

        P, K = self.probabilities, self.n_slices
        ks = np.arange(1, K + 1)[None, None, :]
        obs = self.observed[:, :, None]
        occ = self.occluded[:, None, None]
        rules = {"upward": ks >= obs, "occlusion": ks == obs, "full": ks == K, "all": ks > 0}
        if slice_rule not in rules:
            raise ValueError(f"slice_rule must be one of {sorted(rules)}, got {slice_rule!r}")
        M = np.where(occ, rules[slice_rule], ks == K) & np.isfinite(P).all(axis=3)
        M[:, 1] &= orientations == "both"
        kept = np.ones((len(self), P.shape[3]), dtype=bool)
        if self.size_check is not None:
            kept = self.size_pvalues >= self.size_check
        if orientations == "both" and (turn_below is not None or turn_max_observed is not None):
            allow = np.ones(len(self), dtype=bool)
            if turn_max_observed is not None:
                allow &= self.observed[:, 0] <= turn_max_observed
            if turn_below is not None:
                only = M.copy()
                only[:, 1] = False
                allow &= self._combine(P, only, kept, combine)[1] < turn_below
            M[:, 1] &= allow[:, None]
        v = self._combine(P, M, kept, combine)[0]
        if self.temperature != 1.0:
            v = _temper(v, self.temperature)
        c = v * kept
        total = c.sum(axis=1)
        proba = np.where((total > 0)[:, None], c, v)
        return self.classes[np.argmax(proba, axis=1)], np.where(total > 0, c.max(axis=1), 0.0)

    @staticmethod
    def _combine(P, M, kept, combine: str) -> tuple[np.ndarray, np.ndarray]:
        """Return one probability vector per cloud from its consulted models ``M``, and its score.

        The score is what ``turn_below`` compares: the chosen model's largest
        probability (among the kept classes for "max-kept", all classes where
        none is kept), or the combined vector's largest.
        """
        n, C = P.shape[0], P.shape[3]
        flat, mask = P.reshape(n, -1, C), M.reshape(n, -1)
        if combine in ("max", "max-kept"):
            q = flat
            if combine == "max-kept":
                k = kept | ~kept.any(axis=1, keepdims=True)
                q = np.where(k[:, None, :], flat, 0.0)
            score = np.where(mask, np.nan_to_num(q, nan=-1.0).max(axis=2), -np.inf)
            best = np.argmax(score, axis=1)
            return flat[np.arange(n), best], score[np.arange(n), best]
        w = mask[:, :, None].astype(np.float64)
        if combine == "mean":
            v = (np.nan_to_num(flat) * w).sum(axis=1) / w.sum(axis=1)
        elif combine == "log-mean":
            z = (np.log(np.clip(np.nan_to_num(flat), 1e-12, 1)) * w).sum(axis=1)
            z = z / w.sum(axis=1)
            e = np.exp(z - z.max(axis=1, keepdims=True))
            v = e / e.sum(axis=1, keepdims=True)
        else:
            raise ValueError(f"combine must be max, max-kept, mean or log-mean, got {combine!r}")
        return v, v.max(axis=1)

    def rows(self) -> list[dict[str, Any]]:
        """Return one record per cloud: its answer and which models would have been right.

        Returns
        -------
        rows : list of dict
            Keys ``hidden`` (None without hidden fractions), ``truth`` (None
            without labels), ``occluded``, ``observed``, ``observed_turned``
            (0: no turned view), ``answer``, ``probability`` (its combined
            probability), ``right``, ``right_slices`` and ``right_slices_turned``
            (the slice counts whose model answers the truth, as normalised and
            turned, ``"-"`` for none), and the derived flags ``right_more``
            (some model of more slices than observed is right, as normalised),
            ``right_fewer`` (fewer), ``right_turned`` (some model of the turned
            view is right) and ``none_right`` (no model of either orientation).
        """
        models = self.model_answers()
        out = []
        for i in range(len(self)):
            truth = None if self.y is None else _plain(self.y[i])
            ks = [
                [k + 1 for k in range(self.n_slices) if models[i, o, k] == truth] for o in (0, 1)
            ]
            if truth is None:
                ks = [[], []]
            obs = int(self.observed[i, 0])
            row = {
                "hidden": None if self.hidden is None else round(float(self.hidden[i]), 4),
                "truth": truth,
                "occluded": bool(self.occluded[i]),
                "observed": obs,
                "observed_turned": int(self.observed[i, 1]),
                "answer": _plain(self.answer[i]),
                "probability": round(float(self.confidence[i]), 4),
                "right": None if truth is None else bool(self.answer[i] == truth),
                "right_slices": " ".join(map(str, ks[0])) or "-",
                "right_slices_turned": " ".join(map(str, ks[1])) or "-",
                "right_more": any(k > obs for k in ks[0]),
                "right_fewer": any(k < obs for k in ks[0]),
                "right_turned": bool(ks[1]),
                "none_right": not (ks[0] or ks[1]),
            }
            out.append(row)
        return out


def _plain(value):
    """Return a numpy scalar as the Python value (labels print as themselves)."""
    return value.item() if isinstance(value, np.generic) else value


def _all_models(lib, batch) -> tuple[np.ndarray, np.ndarray]:
    """Return every slice-count model's probabilities for ``batch`` and the observed counts."""
    features, width = lib._reduce(batch)
    K = lib.n_slices_
    (view_set,) = lib.view_sets_
    plans = [[(view_set, k) for k in range(1, K + 1)]] * len(batch)
    raw = lib._consult_raw(features, width, plans)
    observed = np.clip(np.asarray(batch.n_observed_slices), 1, K)
    return np.array(raw, dtype=np.float64).reshape(len(batch), K, -1), observed


def consultation_table(pipeline, clouds, y=None, hidden=None) -> ConsultationTable:
    """Answer clouds with every slice-count model of a library, in both orientations.

    The pipeline's last step must be an :class:`~skslice.ObjectUnityLibrary`
    of a single view set (the default) after a :class:`~skslice.ViewNormalizer`
    step named ``normalize`` (:func:`~skslice.slicing_pipeline`). The clouds
    are described once with ``occluded_end="both"`` (the pipeline's own
    setting is restored afterwards), so that every cloud flagged occluded
    also has its turned view; then every model (``k = 1..K`` slices)
    answers both.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted slicing pipeline.
    clouds : list of ObjectCloud
        The clouds to answer.
    y : array-like of shape (n_samples,), default=None
        True labels (for :meth:`ConsultationTable.rows`).
    hidden : array-like of shape (n_samples,), default=None
        Hidden fractions, kept in the table.

    Returns
    -------
    table : ConsultationTable
        The answers; ``answer`` and ``confidence`` are the pipeline's own.

    Examples
    --------
    >>> from skslice.datasets import load_meshes
    >>> from skslice.evaluation import consultation_table
    >>> from skslice.training import TrainingConfig, train_library
    >>> from skslice import render_view
    >>> meshes = load_meshes(["058_golf_ball", "077_rubiks_cube"])
    >>> cfg = TrainingConfig(azimuth_step=120, elevation_step=80, mirror=False, view_sets=None)
    >>> pipe = train_library(meshes, cfg)
    >>> views = [render_view(m, 30, 20, name=n) for n, m in meshes.items()]
    >>> table = consultation_table(pipe, views, y=list(meshes))
    >>> table.probabilities.shape[:2], [r["right"] for r in table.rows()]
    ((2, 2), [True, True])
    """
    lib = pipeline[-1]
    if len(lib.view_sets_) != 1:
        raise ValueError(
            f"consultation_table needs a library of one view set, got {lib.view_sets_!r}"
        )
    clouds = list(clouds)
    normalize = pipeline.named_steps["normalize"]
    before = normalize.occluded_end
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            normalize.set_params(occluded_end="both")
            batch = pipeline[:-1].transform(clouds)
        finally:
            normalize.set_params(occluded_end=before)
    own = batch
    if before != "both":
        # the views as the pipeline describes them: without the turned records
        own = copy.copy(batch)
        own.turned = None
    answer = lib.predict(own)
    confidence = lib.predict_confidence(own)
    n, K, C = len(batch), lib.n_slices_, lib.classes_.size
    P = np.full((n, 2, K, C), np.nan)
    observed = np.zeros((n, 2), dtype=np.int64)
    P[:, 0], observed[:, 0] = _all_models(lib, batch)
    if batch.turned is not None:
        rows, other = batch.turned
        P[rows, 1], observed[rows, 1] = _all_models(lib, other)
    if lib.size_model_ is not None and lib.size_check is not None:
        size_p = lib.size_model_.pvalues(batch.face_areas, batch.occluded, lib.size_tolerance)
    else:
        size_p = np.ones((n, C))
    return ConsultationTable(
        classes=lib.classes_,
        probabilities=P,
        observed=observed,
        occluded=np.array([o is True for o in batch.occluded], dtype=bool),
        size_pvalues=size_p,
        size_check=lib.size_check if lib.size_model_ is not None else None,
        temperature=float(getattr(lib, "temperature_", 1.0)),
        answer=np.asarray(answer),
        confidence=np.asarray(confidence),
        y=None if y is None else np.asarray(y),
        hidden=None if hidden is None else np.asarray(hidden, dtype=np.float64),
    )
