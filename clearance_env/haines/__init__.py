"""Haines' flypast criterion: h-parameters of a mechanism, the dimensionless flypast problem, the chart."""

from .hparams import Flypast, HainesAnalysis, find_flypasts, haines_parameters

__all__ = ["Flypast", "HainesAnalysis", "find_flypasts", "haines_parameters"]
