"""Calibration: objectives, bounded multi-start fitting, uncertainty and goodness of fit."""

from .fit import (
    DEFAULT_BAND_HZ,
    GLOVE_FREE,
    HAND_FREE,
    PAPER_CAPS,
    calibrate,
    calibrate_glove,
    calibrate_hand,
)
from .objectives import OBJECTIVES
from .result import CalibrationResult
from .uncertainty import CHI2_95, IDENTIFIABLE_RATIO

__all__ = [
    "CHI2_95",
    "DEFAULT_BAND_HZ",
    "GLOVE_FREE",
    "HAND_FREE",
    "IDENTIFIABLE_RATIO",
    "OBJECTIVES",
    "PAPER_CAPS",
    "CalibrationResult",
    "calibrate",
    "calibrate_glove",
    "calibrate_hand",
]
