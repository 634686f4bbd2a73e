"""The objective of a per-step optimiser as a list of cost terms, each a small class with its weight
(:mod:`hoapexp.regen.objective.terms`); config files name them as ``hoapexp.regen.objective.<Term>``."""

from hoapexp.regen.objective.terms import Lag, Predicted, Progress, Rate, RateChange

__all__ = ["Lag", "Predicted", "Progress", "Rate", "RateChange"]
