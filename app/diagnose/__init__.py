"""Diagnosis of missing physics: locate mismatches, attribute them, rank candidates, refit."""

from .attribute import Attribution, attribute
from .diagnosis import Candidate, Diagnosis, diagnose, rms_relative_error
from .locate import Mismatch, locate
from .noise import NoiseLevel, estimate_noise, noise_level
from .report import format_report

__all__ = [
    "Attribution",
    "Candidate",
    "Diagnosis",
    "Mismatch",
    "NoiseLevel",
    "attribute",
    "diagnose",
    "estimate_noise",
    "format_report",
    "locate",
    "noise_level",
    "rms_relative_error",
]
