"""What the record transformers share: their tags and the stateless fit."""

from __future__ import annotations

from sklearn.base import BaseEstimator, TransformerMixin, _fit_context

__all__ = ["RecordTransformer"]


class RecordTransformer(TransformerMixin, BaseEstimator):
    """Base of the transformers whose input is a list of records, not a 2-D array.

    Subclasses are stateless unless they override ``fit``: ``fit`` only
    validates the parameters, and ``transform`` validates them again, so that
    a transformer can be used without being fitted.
    """

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.requires_fit = False
        tags.non_deterministic = False
        return tags

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Validate the parameters; nothing is learned.

        Parameters
        ----------
        X : list
            Ignored apart from its presence.
        y : None
            Ignored.

        Returns
        -------
        self : object
        """
        return self
