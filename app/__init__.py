"""GloveLab: predict, calibrate and diagnose glove vibration transmissibility to the palm."""

__version__ = "0.1.0"
__all__ = ["__version__"]
