"""The paper's objective on the demo median apparent mass behaves like the paper's fit."""

import numpy as np
from scipy.signal import find_peaks

from app.calibrate import calibrate_hand
from app.demo import demo_dataset_paths
from app.io import read_spectrum
from app.physics import apparent_mass, paper_model


def test_paper_objective_on_demo_gives_paper_resonances_and_underestimation():
    model = paper_model()
    am = read_spectrum(demo_dataset_paths()["apparent_mass"], "apparent_mass")
    fit = calibrate_hand(model, am, objective="paper", band_hz=(20.0, 200.0))
    f = np.arange(0.25, 200.0, 0.25)
    peaks = f[find_peaks(np.abs(apparent_mass(model, f, fit.values)))[0]]
    # the paper: "resonances at about 12 Hz and about 40 Hz in the fitted apparent mass"
    assert len(peaks) == 2
    assert 10.0 <= peaks[0] <= 15.0 and 36.0 <= peaks[1] <= 46.0
    # ... and the fit underestimates the measured apparent mass above about 34 Hz
    high = am.band(40.0, 200.0)
    ratio = np.abs(apparent_mass(model, high.freq_hz, fit.values)) / high.magnitude
    assert np.median(ratio) < 0.9 and np.mean(ratio < 1) > 0.9
    low = am.band(20.0, 30.0)
    ratio_low = np.abs(apparent_mass(model, low.freq_hz, fit.values)) / low.magnitude
    assert abs(np.median(ratio_low) - 1) < 0.06
    # k2 and c2 are what the data cannot determine
    assert not fit.identifiable["k2"] and not fit.identifiable["c2"]
