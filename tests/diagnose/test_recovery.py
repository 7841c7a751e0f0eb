"""Each candidate extension recovers its own parameters from data it generated (known values).

A sasmodels-style table: for every row, the paper's model with the extension at the row's values
generates all three measured spectra on lab grids, with 1 % complex Gaussian noise of a fixed
seed and its ``std`` column; the extension's parameters named in the row are then fitted (the
extension's other parameters at their null) through the public fitting API
(`app.calibrate.prepare`, `search`, `summarise`), warm-started from the best points of the
extension's own start grid, screened in one batched call, never from the truth (no truth value
is a grid value). Each recovered value must lie within the row's relative tolerance of the
truth and within four standard errors of it, and the fit must reach the noise (reduced
chi-square near 1), so that a start grid or bounds that miss the physical range, or an
unidentifiable parameterisation, fail.

Twice: with the base at its true values, and with a base unlike the defaults refitted together
with the extension from the defaults (the hand to all data, the glove too), as the diagnosis
fits a candidate; there the correlations with ``k4``, ``c4`` and ``m_ts`` widen the tolerance.
And beyond the table, random truths drawn over each extension's plausible ranges, which the
start grid must reach as well.
"""

import itertools

import numpy as np
import pytest

from app.calibrate import GLOVE_FREE, HAND_FREE, prepare, search, summarise
from app.diagnose import extensions
from app.physics import Spectrum, apparent_mass, dynamic_stiffness, paper_model, transmissibility

BASE = paper_model()
#: Lab grids: hand and material tests to 1 kHz, the glove test over ISO 10819's range.
GRIDS = {
    "apparent_mass": np.geomspace(10.0, 1000.0, 100),
    "dynamic_stiffness": np.geomspace(10.0, 1000.0, 100),
    "transmissibility": np.geomspace(16.0, 1250.0, 100),
}
FUNCS = {
    "apparent_mass": apparent_mass,
    "dynamic_stiffness": dynamic_stiffness,
    "transmissibility": transmissibility,
}
#: Relative standard deviation of the complex noise.
NOISE = 0.01
#: Warm starts taken from the screened grid.
STARTS = 3
#: A base unlike the defaults (factors on them) for the joint fits, and what is refitted of it
#: (k2 and c2, the paper's capped near-zero wrist, stay at their values).
BASE_TRUTH = {"k1": 1.2, "c1": 0.85, "kr3": 1.15, "cr3": 0.9, "m_ts": 1.1, "k4": 0.85, "c4": 1.2}
BASE_FREE = tuple(n for n in (*HAND_FREE, *GLOVE_FREE) if n not in ("k2", "c2"))
#: Relative tolerance of the joint fits.
JOINT_RTOL = 0.15

#: (effect, true values of the fitted parameters, relative tolerance), within the plausible
#: ranges; the issue-13 cases are the tissue truth-equivalents and the 0.2 g uncancelled mass.
TABLE = [
    ("arm_inertia", {"m_arm": 1.0, "k_arm": 3e4, "c_arm": 30.0}, 0.05),
    ("arm_inertia", {"m_arm": 0.4, "k_arm": 5e3, "c_arm": 8.0}, 0.05),
    ("glove_preload", {"preload_k": 1.4, "preload_c": 1.1}, 0.02),
    ("glove_preload", {"preload_k": 0.6, "preload_c": 1.8}, 0.02),
    ("glove_preload", {"preload_k": 3.5}, 0.02),
    ("glove_viscoelasticity", {"k_frac": 800.0, "beta_frac": 0.25}, 0.05),
    ("glove_viscoelasticity", {"k_frac": 5000.0, "beta_frac": 0.1}, 0.05),
    ("glove_viscoelasticity", {"k_frac": -400.0, "beta_frac": 0.5}, 0.05),
    ("glove_viscoelasticity", {"k_mx": 1500.0, "f_mx": 45.0}, 0.05),
    (
        "glove_viscoelasticity",
        {"k_frac": 600.0, "beta_frac": 0.45, "k_mx": 900.0, "f_mx": 120.0},
        0.1,
    ),
    ("interface_mass", {"m_i": 0.017}, 0.02),
    ("interface_mass", {"m_i": 0.003}, 0.05),
    ("interface_mass", {"m_i": 0.011, "h_c": 3e-6, "c_c": 40.0}, 0.1),
    ("sensor_delay", {"tau_am": 2e-4}, 0.02),
    ("sensor_delay", {"tau_ks": 5e-5, "tau_tr": -2e-4}, 0.05),
    ("sensor_delay", {"tau_tr": 8e-4}, 0.02),
    ("sensor_resonance", {"t_res_tr": 1 / 800, "q_res_tr": 5.0}, 0.02),
    ("sensor_resonance", {"t_res_am": 1 / 1500, "q_res_am": 10.0}, 0.05),
    ("sensor_resonance", {"t_res_ks": 1 / 1200, "q_res_ks": 8.0}, 0.05),
    ("sensor_resonance", {"t_res_am": -1 / 900, "q_res_am": 8.0}, 0.05),
    ("sensor_resonance", {"t_res_tr": -1 / 1000, "q_res_tr": 6.0}, 0.05),
    ("tissue_layer", {"m_layer": 0.015, "q_layer": 0.05, "eta_layer": 0.025}, 0.05),
    ("tissue_layer", {"m_layer": 0.025, "q_layer": 0.004, "eta_layer": 0.01}, 0.05),
    ("tissue_layer", {"m_layer": 0.01, "q_layer": 0.3, "eta_layer": 3.0}, 0.05),
    ("uncancelled_mass", {"m_ua": 0.0002}, 0.15),
    ("uncancelled_mass", {"m_ua": -0.002, "m_uk": 0.015}, 0.02),
    ("uncancelled_mass", {"m_uk": 0.05}, 0.02),
]


def _data(model, truth, seed):
    rng = np.random.default_rng(seed)
    data = {}
    for q, f in GRIDS.items():
        clean = FUNCS[q](model, f, truth)
        std = NOISE * np.abs(clean)
        noise = std / np.sqrt(2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
        data[q] = Spectrum(f, clean + noise, q, std=std, name=f"synthetic {q}")
    return data


def _grid_starts(problem, module, free):
    """The `STARTS` best distinct points of the extension's grid over `free`, screened at once."""
    points = np.array(list(itertools.product(*(module.grid[n] for n in free))), dtype=float)
    cost = problem.cost_at({n: points[:, j : j + 1] for j, n in enumerate(free)})
    best = np.argsort(np.broadcast_to(cost, points.shape[:1]), kind="stable")[:STARTS]
    return [dict(zip(free, map(float, points[i]), strict=True)) for i in best]


def test_every_extension_has_rows():
    assert {effect for effect, _, _ in TABLE} == {m.name for m in extensions.discover()}
    for effect, truth, _ in TABLE:
        module = extensions.get(effect)
        plausible = getattr(module, "plausible", {})
        for name, value in truth.items():
            lo, hi = plausible.get(name, module.PARAMETERS[name].bounds)
            assert lo <= value <= hi, (effect, name)
            assert name in module.grid, (effect, name)
            assert value not in module.grid[name], "a start must not be the truth"


IDS = [f"{e}-{'-'.join(f'{k}={v:.3g}' for k, v in t.items())}" for e, t, _ in TABLE]


def _check(result, truth, rtol):
    assert result.chi2_reduced < 1.3, "the fit did not reach the noise: a local optimum"
    for name, value in truth.items():
        fitted, stderr = result.values[name], result.stderr[name]
        assert abs(fitted - value) <= rtol * abs(value), (name, fitted, value)
        assert abs(fitted - value) <= 4 * stderr, (name, fitted, value, stderr)


@pytest.mark.parametrize(("effect", "truth", "rtol"), TABLE, ids=IDS)
def test_extension_recovers_its_own_parameters(effect, truth, rtol):
    module = extensions.get(effect)
    model = module.apply(BASE)
    data = _data(model, truth, seed=sum(map(ord, effect)) + len(truth))
    free = tuple(truth)
    problem = prepare(model, data, free, band_hz=None)
    starts = _grid_starts(problem, module, free)
    found = search(problem, starts=STARTS, warm_starts=starts)
    _check(summarise(problem, found, profile="none"), truth, rtol)


@pytest.mark.parametrize(("effect", "truth", "rtol"), TABLE, ids=IDS)
def test_extension_recovers_its_parameters_with_the_base_refitted(effect, truth, rtol):
    module = extensions.get(effect)
    model = module.apply(BASE)
    base_truth = {n: model.params[n].default * factor for n, factor in BASE_TRUTH.items()}
    data = _data(model, {**base_truth, **truth}, seed=sum(map(ord, effect)) + 7)
    free = tuple(truth)
    # the grid is screened with the base at its defaults: the truth is not known
    starts = _grid_starts(prepare(model, data, free, band_hz=None), module, free)
    problem = prepare(model, data, BASE_FREE + free, band_hz=None)
    defaults = {n: model.params[n].default for n in BASE_FREE}
    found = search(problem, starts=STARTS, warm_starts=[{**defaults, **s} for s in starts])
    _check(summarise(problem, found, profile="none"), truth, max(rtol, JOINT_RTOL))


#: Random plausible truths per extension (beyond the table: the grid must reach them all).
DRAWS = 4


def _draw(module, rng, index):
    """Random values of the extension's grid parameters within their plausible ranges.

    One channel of a channel-wise extension at a time (its parameters and their dependents);
    log-uniform over a positive range (from a hundredth of its top when it starts at 0), over
    two decades of magnitude with a random sign when it spans zero.
    """
    names = list(module.grid)
    channel = getattr(module, "channel", {})
    if channel:
        depends = getattr(module, "depends", {})
        quantities = sorted(set(channel.values()))
        q = quantities[index % len(quantities)]
        names = [n for n in names if channel.get(n, channel.get(depends.get(n))) == q]
    truth = {}
    for name in names:
        lo, hi = getattr(module, "plausible", {}).get(
            name, (min(module.grid[name]), max(module.grid[name]))
        )
        if lo < 0:
            top = max(-lo, hi)
            value = rng.choice((-1.0, 1.0)) * np.exp(rng.uniform(np.log(top / 100), np.log(top)))
            truth[name] = float(np.clip(value, lo, hi))
        else:
            lo = lo if lo > 0 else hi / 100
            truth[name] = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return truth


@pytest.mark.parametrize("module", extensions.discover(), ids=lambda m: m.name)
def test_extension_recovers_random_plausible_values(module):
    # the start grid must carry the fit to any plausible truth, not only to the table's rows:
    # the fit reaches the noise and covers the truth (where the data pin a parameter down
    # loosely, as a wrist spring behind a strong damper, its interval is wide and honest)
    rng = np.random.default_rng(sum(map(ord, module.name)))
    model = module.apply(BASE)
    for index in range(DRAWS):
        truth = _draw(module, rng, index)
        data = _data(model, truth, seed=index)
        free = tuple(truth)
        problem = prepare(model, data, free, band_hz=None)
        starts = _grid_starts(problem, module, free)
        result = summarise(
            problem, search(problem, starts=STARTS, warm_starts=starts), profile="none"
        )
        assert result.chi2_reduced < 1.3, truth
        for name, value in truth.items():
            assert abs(result.values[name] - value) <= 4 * result.stderr[name], (name, truth)
