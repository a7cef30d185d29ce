"""Haines' flypast criterion: h-parameters of a mechanism, the dimensionless flypast problem, the chart."""

from .chart import ChartData, ThresholdSurface, build_chart, load_chart, shipped_surface, threshold_surface
from .flypast import FlypastSettings, Threshold, ThresholdSettings, h1_threshold, min_normal_force
from .hparams import Flypast, HainesAnalysis, find_flypasts, haines_parameters, place_on_chart

__all__ = [
    "ChartData",
    "Flypast",
    "FlypastSettings",
    "HainesAnalysis",
    "Threshold",
    "ThresholdSettings",
    "ThresholdSurface",
    "build_chart",
    "find_flypasts",
    "h1_threshold",
    "haines_parameters",
    "load_chart",
    "min_normal_force",
    "place_on_chart",
    "shipped_surface",
    "threshold_surface",
]
