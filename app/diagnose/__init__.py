"""Diagnosis of missing physics: locate mismatches, attribute them, search the effects, refit."""

from .attribute import Attribution, attribute
from .diagnosis import (
    VERDICTS,
    Diagnosis,
    Effect,
    Remaining,
    check_data,
    diagnose,
    rms_relative_error,
    start_parameters,
)
from .locate import Mismatch, locate
from .noise import NoiseLevel, estimate_noise, noise_level
from .report import format_report, to_json

__all__ = [
    "VERDICTS",
    "Attribution",
    "Diagnosis",
    "Effect",
    "Mismatch",
    "NoiseLevel",
    "Remaining",
    "attribute",
    "check_data",
    "diagnose",
    "estimate_noise",
    "format_report",
    "locate",
    "noise_level",
    "rms_relative_error",
    "start_parameters",
    "to_json",
]
