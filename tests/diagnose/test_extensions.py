"""One generic test over every candidate extension: metadata, defaults, exact null, order."""

import itertools

import numpy as np
import pytest

from app.calibrate import GLOVE_FREE, HAND_FREE
from app.diagnose import extensions
from app.physics import (
    STAGES,
    ParameterTable,
    apparent_mass,
    dynamic_stiffness,
    paper_model,
    transmissibility,
)

MODULES = extensions.discover()
BASE = paper_model()
FREQ_HZ = np.geomspace(2.0, 2000.0, 400)
FUNCS = {
    "apparent_mass": apparent_mass,
    "dynamic_stiffness": dynamic_stiffness,
    "transmissibility": transmissibility,
}
#: What each stage may change.
CHANGES = {
    "hand": {"apparent_mass", "transmissibility"},
    "glove": {"dynamic_stiffness", "transmissibility"},
    "coupling": {"transmissibility"},
    "fixture": {"apparent_mass", "dynamic_stiffness", "transmissibility"},
    "sensor": {"apparent_mass", "dynamic_stiffness", "transmissibility"},
}


def test_required_effect_ids_exist():
    names = {m.name for m in MODULES}
    assert {
        "arm_inertia",
        "tissue_layer",
        "glove_viscoelasticity",
        "interface_mass",
        "sensor_delay",
    } <= names
    assert len(names) == len(MODULES)


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_metadata_valid(module):
    assert module.__doc__ and len(module.__doc__.splitlines()[0]) <= 100
    assert "Null" in module.__doc__ and "Reference" in module.__doc__
    assert module.name == module.__name__.rsplit(".", 1)[1]
    assert module.title and module.physics and module.measurement
    # the report reads "it changes the <measurement>"
    assert not module.measurement.startswith(("the ", "The ")), module.measurement
    assert module.applies_to in extensions.APPLIES_TO
    assert module.stage in STAGES
    if module.stage in extensions.APPLIES_TO:
        assert module.applies_to == module.stage
    assert not hasattr(module, "null"), "the null values are the parameter defaults"
    assert isinstance(module.PARAMETERS, ParameterTable) and len(module.PARAMETERS) >= 1
    assert not set(module.PARAMETERS) & set(BASE.params), "names must not clash with the base"
    assert set(module.grid) <= set(module.PARAMETERS)
    for p in module.PARAMETERS.values():
        lo, hi = p.bounds
        assert np.isfinite([p.default, lo, hi]).all()
        assert lo < hi and lo <= p.default <= hi, p.name
        assert p.unit and p.description
        assert all(lo <= v <= hi for v in module.grid.get(p.name, ())), p.name
    for name, (lo, hi) in getattr(module, "plausible", {}).items():
        assert module.PARAMETERS[name].bounds[0] <= lo < hi <= module.PARAMETERS[name].bounds[1]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_null_reproduces_base_model(module):
    ext = module.apply(BASE)
    assert ext.extensions == (module.name,)
    assert set(ext.params) == set(BASE.params) | set(module.PARAMETERS)
    for quantity, fn in FUNCS.items():
        base = fn(BASE, FREQ_HZ)
        for values in (extensions.null(module), {}):  # explicit null, and the defaults
            np.testing.assert_allclose(
                fn(ext, FREQ_HZ, values), base, rtol=1e-12, atol=0, err_msg=quantity
            )


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_effect_changes_only_what_it_claims(module):
    ext = module.apply(BASE)
    point = {name: values[-1] for name, values in module.grid.items()}
    changed = set()
    for quantity, fn in FUNCS.items():
        rel = np.abs(fn(ext, FREQ_HZ, point) / fn(BASE, FREQ_HZ) - 1)
        if rel.max() > 1e-6:
            changed.add(quantity)
    assert changed, "a non-null value must change some quantity"
    assert changed <= CHANGES[module.stage]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_vectorised_parameter_sets(module):
    ext = module.apply(BASE)
    name = next(iter(module.grid))
    values = np.array(module.grid[name], float)[:, None]
    shapes = set()
    for fn in FUNCS.values():
        batch = fn(ext, FREQ_HZ, {name: values})
        shapes.add(batch.shape)
        one = fn(ext, FREQ_HZ, {name: float(values[-1, 0])})
        np.testing.assert_allclose(
            np.broadcast_to(batch, (values.size, FREQ_HZ.size))[-1], one, rtol=1e-12
        )
    assert (values.size, FREQ_HZ.size) in shapes


def _point(module):
    """A non-null point of the extension: the last value of each grid parameter."""
    return {name: values[-1] for name, values in module.grid.items()}


@pytest.mark.parametrize(
    ("first", "second"),
    list(itertools.combinations(MODULES, 2)),
    ids=lambda m: m.name,
)
def test_every_pair_gives_one_model_whatever_the_order(first, second):
    # the model with two effects must not depend on the order they were added in (a variant
    # that captured the glove law, or put physics in the measurement chain, used to differ)
    point = {**_point(first), **_point(second)}
    one = second.apply(first.apply(BASE))
    other = first.apply(second.apply(BASE))
    assert set(one.params) == set(other.params)
    for quantity, fn in FUNCS.items():
        np.testing.assert_allclose(
            fn(one, FREQ_HZ, point),
            fn(other, FREQ_HZ, point),
            rtol=1e-12,
            atol=0,
            err_msg=quantity,
        )


def test_interface_mass_sees_the_final_glove_law():
    # TR = K_g / (K_g - omega^2 (M_ap + m_i)) with the viscoelastic glove's K_g, in both orders
    im, gv = extensions.get("interface_mass"), extensions.get("glove_viscoelasticity")
    point = {"m_i": 0.02, "k_frac": 800.0, "beta_frac": 0.4}
    w2 = (2 * np.pi * FREQ_HZ) ** 2
    for ext in (im.apply(gv.apply(BASE)), gv.apply(im.apply(BASE))):
        k_g = dynamic_stiffness(ext, FREQ_HZ, point)
        m_ap = apparent_mass(ext, FREQ_HZ, point)
        expected = k_g / (k_g - w2 * (m_ap + 0.02))
        np.testing.assert_allclose(transmissibility(ext, FREQ_HZ, point), expected, rtol=1e-12)


def test_sensor_delay_acts_on_the_coupled_transmissibility():
    # the delay multiplies the measured TR, whatever comes before it in the model
    im, sd = extensions.get("interface_mass"), extensions.get("sensor_delay")
    ext = sd.apply(im.apply(BASE))
    without = im.apply(BASE)
    ratio = transmissibility(ext, FREQ_HZ, {"m_i": 0.02, "tau_tr": 2e-4}) / transmissibility(
        without, FREQ_HZ, {"m_i": 0.02}
    )
    np.testing.assert_allclose(ratio, np.exp(-2j * np.pi * FREQ_HZ * 2e-4), rtol=1e-12)


def test_an_effect_is_added_once_and_in_a_known_stage():
    module = MODULES[0]
    ext = module.apply(BASE)
    with pytest.raises(ValueError, match="already in model"):
        module.apply(ext)
    with pytest.raises(ValueError, match="stage 'optics'"):
        BASE.vary("lens", ParameterTable([]), "optics", lambda *a: a)


def test_unknown_effect_is_refused_with_the_known_ids():
    with pytest.raises(ValueError, match="known effects: arm_inertia"):
        extensions.get("gravity")


def test_interface_mass_matches_impedance_form_with_added_mass():
    from app.physics import Spectrum, impedance_transmissibility

    module = extensions.get("interface_mass")
    ext = module.apply(BASE)
    f = FREQ_HZ[FREQ_HZ < 1500]
    am = Spectrum(f, apparent_mass(BASE, f), "apparent_mass")
    ks = Spectrum(f, dynamic_stiffness(BASE, f), "dynamic_stiffness")
    ref = impedance_transmissibility(am, ks, added_mass_kg=0.02)
    np.testing.assert_allclose(transmissibility(ext, f, {"m_i": 0.02}), ref.values, rtol=1e-10)


def test_sensor_delay_is_a_pure_linear_phase():
    ext = extensions.get("sensor_delay").apply(BASE)
    tau = 2e-4
    ratio = apparent_mass(ext, FREQ_HZ, {"tau_am": tau}) / apparent_mass(BASE, FREQ_HZ)
    np.testing.assert_allclose(np.abs(ratio), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.angle(ratio), np.angle(np.exp(-2j * np.pi * FREQ_HZ * tau)))


def test_arm_inertia_adds_the_arm_mass_at_low_frequency():
    ext = extensions.get("arm_inertia").apply(BASE)
    f = np.array([0.2])
    p = {"m_arm": 1.2, "k_arm": 1e5, "c_arm": 0.01, "k2": 1e-3, "c2": 1e-5}
    # far below every resonance the whole hand moves rigidly: M_ap -> m_ts + m1 + m2 + m_arm
    expected = 0.006 + 0.28 + 0.09 + 1.2
    assert abs(apparent_mass(ext, f, p)[0]) == pytest.approx(expected, rel=2e-3)


# --- the declaration contract (signature, band_hz, requires, channel, depends) -----------------

#: The measured range the declarations are judged on (ISO 10819's upper limit 1250 Hz).
FIT_HZ = np.geomspace(10.0, 1250.0, 80)
#: The base parameters each supplied quantity lets a fit move.
BASE_FREE = {
    "apparent_mass": HAND_FREE,
    "dynamic_stiffness": GLOVE_FREE,
    "transmissibility": HAND_FREE + GLOVE_FREE,
}
SUBSETS = [
    s for r in (1, 2, 3) for s in itertools.combinations(tuple(FUNCS), r)
]  # every non-empty subset of the measurements


def _grid_points(module, plausible_only=False):
    """The extension's whole start grid as ``{name: (P, 1) array}`` (optionally the plausible
    points only), for one vectorised model call."""
    points = np.array(list(itertools.product(*module.grid.values())), dtype=float)
    if plausible_only:
        keep = np.ones(len(points), dtype=bool)
        for j, name in enumerate(module.grid):
            lo, hi = getattr(module, "plausible", {}).get(name, (-np.inf, np.inf))
            keep &= (points[:, j] >= lo) & (points[:, j] <= hi)
        points = points[keep]
    return {name: points[:, j : j + 1] for j, name in enumerate(module.grid)}


def _ratios(module, point, freq_hz=FREQ_HZ):
    """``{quantity: extended / base}``; shape ``(P, nf)`` for a vectorised `point`."""
    ext = module.apply(BASE)
    size = max((np.size(v) for v in point.values()), default=1)
    return {
        q: np.broadcast_to(fn(ext, freq_hz, point) / fn(BASE, freq_hz), (size, freq_hz.size))
        for q, fn in FUNCS.items()
    }


def test_version_2_effect_ids_exist():
    names = {m.name for m in MODULES}
    assert {"glove_preload", "sensor_resonance", "uncancelled_mass"} <= names


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_declarations_are_complete(module):
    for attr in extensions.DECLARED:
        assert hasattr(module, attr), attr
    assert set(module.requires) == set(module.PARAMETERS)
    assert module.signature and set(module.signature) <= set(FUNCS)
    assert set(module.signature) <= CHANGES[module.stage]
    assert next(iter(module.grid)) in module.PARAMETERS  # the first grid parameter: the size
    for name in getattr(module, "depends", {}):
        assert name != next(iter(module.grid)), "the size parameter depends on nothing"


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_signature_is_what_the_model_changes(module):
    # over the whole start grid: nothing outside the signature changes, a part left out of it
    # is unchanged to round-off, and everything declared does change somewhere
    seen = {}
    for q, ratio in _ratios(module, _grid_points(module)).items():
        magnitude = np.max(np.abs(np.abs(ratio) - 1))
        phase = np.max(np.abs(np.angle(ratio)))
        parts = module.signature.get(q, ())
        if "magnitude" not in parts:
            assert magnitude < 1e-12, q
        if "phase" not in parts:
            assert phase < 1e-12, q
        seen[q] = {part for part, d in (("magnitude", magnitude), ("phase", phase)) if d > 1e-6}
    assert {q: parts for q, parts in seen.items() if parts} == {
        q: set(parts) for q, parts in module.signature.items()
    }


@pytest.mark.parametrize(
    "module", [m for m in MODULES if m.band_hz is not None], ids=lambda m: m.name
)
def test_band_holds_the_change(module):
    # for plausible grid points, outside band_hz no quantity changes by more than a tenth of
    # the largest change (a broad effect declares None)
    lo, hi = module.band_hz
    outside = (FREQ_HZ < lo) | (FREQ_HZ > hi)
    ratios = _ratios(module, _grid_points(module, plausible_only=True))
    change = np.max([np.abs(r - 1) for r in ratios.values()], axis=0)  # (P, nf)
    largest = change.max(axis=1)
    active = largest > 1e-9  # not the null point of the grid
    assert active.any()
    assert np.all(change[active][:, outside].max(axis=1) <= 0.1 * largest[active])


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_grid_reaches_across_the_plausible_range(module):
    # issue 13: the start grid must reach the physical range, not a corner of it: its extremes
    # lie within the outer quarters of each plausible range (log space for log parameters)
    for name, values in module.grid.items():
        if name not in getattr(module, "plausible", {}):
            continue
        lo, hi = module.plausible[name]
        p = module.PARAMETERS[name]
        log = p.log and p.bounds[0] > 0
        u = np.log if log else (lambda x: np.asarray(x, float))
        span = u(hi) - u(lo)
        assert u(min(values)) <= u(lo) + span / 4, name
        assert u(max(values)) >= u(hi) - span / 4, name


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_channel_parameters_act_on_their_quantity_only(module):
    channel = getattr(module, "channel", {})
    for name, quantity in channel.items():
        value = next(v for v in module.grid[name][::-1] if v != module.PARAMETERS[name].default)
        point = {name: value}
        size = getattr(module, "depends", {}).get(name)
        if size is None:  # a size parameter: alone
            for q, ratio in _ratios(module, point).items():
                assert (np.max(np.abs(ratio - 1)) > 1e-9) == (q == quantity), (name, q)


@pytest.mark.parametrize(
    "module", [m for m in MODULES if getattr(m, "depends", {})], ids=lambda m: m.name
)
def test_dependent_parameters_do_nothing_without_their_size(module):
    depends = module.depends
    for name, size in depends.items():
        sizes = {size: module.PARAMETERS[size].default}
        for value in (*module.grid.get(name, ()), *module.PARAMETERS[name].bounds):
            for q, ratio in _ratios(module, {**sizes, name: value}).items():
                # round-off only (a stiff massless branch is solved to about 1e-11)
                np.testing.assert_allclose(ratio, 1.0, rtol=0, atol=1e-9, err_msg=f"{name} {q}")


def _typical(module):
    """A typical non-null point: two thirds up each grid parameter's values."""
    return {name: values[2 * len(values) // 3] for name, values in module.grid.items()}


def _sin_to_span(module, point, supplied, name, others):
    """Sine of the angle between the fit-space derivative of the supplied log-predictions with
    respect to `name` and the span of those with respect to `others` (0: not identifiable)."""
    ext = module.apply(BASE)
    table = ext.params

    def stacked(values):
        parts = [np.log(FUNCS[q](ext, FIT_HZ, values)) for q in supplied]
        z = np.concatenate(parts)
        return np.concatenate([z.real, z.imag])

    def column(param):
        x = {**table.defaults(), **point}[param]
        p = table[param]
        step = 1e-6 * (x if p.log and p.bounds[0] > 0 and x > 0 else p.bounds[1] - p.bounds[0])
        return (stacked({**point, param: x + step}) - stacked({**point, param: x - step})) / 2

    target = column(name)
    a = np.column_stack([column(o) for o in others])
    residual = target - a @ np.linalg.lstsq(a, target, rcond=None)[0]
    return np.linalg.norm(residual) / np.linalg.norm(target)


@pytest.mark.parametrize(
    ("module", "supplied"),
    [(m, s) for m in MODULES for s in SUBSETS if extensions.identifiable(m, s)],
    ids=lambda x: x if isinstance(x, str) else getattr(x, "name", None) or "+".join(x),
)
def test_requires_names_parameters_the_data_can_identify(module, supplied):
    # every parameter `identifiable` returns must move the supplied predictions in a direction
    # that the base parameters those data let a fit move (and the other identifiable ones)
    # cannot reproduce
    names = extensions.identifiable(module, supplied)
    point = _typical(module)
    base_free = sorted({n for q in supplied for n in BASE_FREE[q]})
    for name in names:
        others = [*base_free, *(n for n in names if n != name)]
        assert _sin_to_span(module, point, supplied, name, others) > 1e-3, name


@pytest.mark.parametrize(
    ("effect", "name", "supplied"),
    [
        ("uncancelled_mass", "m_ua", ("apparent_mass",)),
        ("uncancelled_mass", "m_ua", ("apparent_mass", "dynamic_stiffness")),
        ("interface_mass", "m_i", ("transmissibility",)),
        ("interface_mass", "m_i", ("dynamic_stiffness", "transmissibility")),
        ("glove_preload", "preload_k", ("apparent_mass", "transmissibility")),
    ],
)
def test_an_exactly_absorbed_parameter_is_declared_unidentifiable(effect, name, supplied):
    # without the quantity that sees the true m_ts, an extra mass is m_ts exactly (an adapter
    # on a rigid contact; on a compliant one it is declared unidentifiable all the same, as the
    # contact is then the tissue's); without the dynamic stiffness, a preloaded glove is just
    # another k4
    module = extensions.get(effect)
    assert name not in extensions.identifiable(module, supplied)
    base_free = sorted({n for q in supplied for n in BASE_FREE[q]})
    point = {**_point(module), **({"h_c": 0.0} if effect == "interface_mass" else {})}
    assert _sin_to_span(module, point, supplied, name, base_free) < 1e-6


def test_identifiable_follows_requires_and_depends():
    delay = extensions.get("sensor_delay")
    assert extensions.identifiable(delay, ["apparent_mass"]) == ("tau_am",)
    resonance = extensions.get("sensor_resonance")
    assert extensions.identifiable(resonance, ["transmissibility"]) == ("t_res_tr", "q_res_tr")
    preload = extensions.get("glove_preload")
    assert extensions.identifiable(preload, ["apparent_mass", "transmissibility"]) == ()
    assert extensions.identifiable(preload, FUNCS) == ("preload_k", "preload_c")
    mass = extensions.get("uncancelled_mass")
    assert extensions.identifiable(mass, ["apparent_mass", "dynamic_stiffness"]) == ("m_uk",)


def test_a_malformed_declaration_is_refused_naming_the_field():
    import types

    module = types.SimpleNamespace(
        PARAMETERS=extensions.get("interface_mass").PARAMETERS,
        signature={"apparent_mass": ("modulus",)},
        band_hz=None,
        requires={"m_i": (("transmissibility",),)},
    )
    with pytest.raises(ValueError, match="fake: signature of apparent_mass"):
        extensions._check_declarations("fake", module)
    module.signature = {"transmissibility": ("magnitude",)}
    module.requires = {}
    with pytest.raises(ValueError, match="fake: requires must name every parameter"):
        extensions._check_declarations("fake", module)


# --- the three version-2 candidates against closed forms ---------------------------------------


def test_glove_preload_scales_the_kelvin_voigt_glove_in_the_transmissibility_only():
    ext = extensions.get("glove_preload").apply(BASE)
    point = {"preload_k": 1.4, "preload_c": 0.7}
    scaled = {"k4": 1.4 * 1379.0, "c4": 0.7 * 4.12}
    np.testing.assert_allclose(
        transmissibility(ext, FREQ_HZ, point), transmissibility(BASE, FREQ_HZ, scaled), rtol=1e-12
    )
    np.testing.assert_array_equal(
        dynamic_stiffness(ext, FREQ_HZ, point), dynamic_stiffness(BASE, FREQ_HZ)
    )


RIVALS = [(m, r) for m in MODULES for r in getattr(m, "rivals", ())]


@pytest.mark.parametrize(("module", "rival"), RIVALS, ids=lambda x: x.name)
def test_a_rival_at_its_null_is_the_base_and_away_from_it_changes_its_stage_only(module, rival):
    assert isinstance(rival, extensions.Rival) and rival.title and rival.advice
    assert rival.name not in {m.name for m in MODULES}, "a rival is not a candidate"
    ext = rival.apply(BASE)
    away = {  # inside the plausible range, away from the null (a range may hold 0)
        n: float(np.sqrt(lo * hi)) * 1.3 if lo > 0 else 0.5 * hi
        for n, (lo, hi) in rival.plausible.items()
    }
    for quantity, func in FUNCS.items():
        np.testing.assert_allclose(func(ext, FREQ_HZ), func(BASE, FREQ_HZ), rtol=1e-12)
        changed = not np.allclose(func(ext, FREQ_HZ, away), func(BASE, FREQ_HZ), rtol=1e-6)
        assert changed == (quantity in CHANGES[rival.stage]), quantity
    assert rival.describe(away)
    # optional parameters are the rival's own, and its nested form (them at their null) still
    # has a plausible size to fit
    assert set(rival.optional) <= set(rival.PARAMETERS)
    assert not set(rival.optional) & set(rival.plausible)


def test_a_glove_scaled_alike_is_exactly_its_rival_a_hand_scaled_by_the_inverse():
    # TR = s K / (s K + S) = K / (K + S / s): the glove x s in the transmissibility test is a
    # hand whose driving-point stiffness there is S / s; with unequal factors they differ
    module = extensions.get("glove_preload")
    glove = module.apply(BASE)
    (hand,) = [r.apply(BASE) for r in module.rivals if r.name == "hand_in_tr"]
    for s in (0.6, 1.7):
        np.testing.assert_allclose(
            transmissibility(glove, FREQ_HZ, {"preload_k": s, "preload_c": s}),
            transmissibility(hand, FREQ_HZ, {"grip_k": 1 / s, "grip_c": 1 / s}),
            rtol=1e-12,
        )
    unequal = transmissibility(glove, FREQ_HZ, {"preload_k": 1.6, "preload_c": 0.8})
    mirrored = transmissibility(hand, FREQ_HZ, {"grip_k": 1 / 1.6, "grip_c": 1 / 0.8})
    assert np.max(np.abs(unequal / mirrored - 1)) > 0.01


@pytest.mark.parametrize("hand_effect", [None, "arm_inertia"])
def test_the_palm_tissue_rival_is_the_hand_with_its_tissue_scaled_in_the_transmissibility(
    hand_effect,
):
    # the reference: the same hand built with k1 and c1 scaled, its transmissibility computed
    # from scratch; the rival recovers the hand behind the tissue (an arm at the palm included)
    # from S_hand alone
    base = BASE if hand_effect is None else extensions.get(hand_effect).apply(BASE)
    values = {} if hand_effect is None else {"m_arm": 1.2, "k_arm": 9e3, "c_arm": 40.0}
    (rival,) = [r for r in extensions.get("glove_preload").rivals if r.name == "hand_tissue_in_tr"]
    ext = rival.apply(base)
    p = base.resolve(values)
    for a, b in ((1.8, 1.3), (0.6, 2.0)):
        scaled = dict(values, k1=a * p["k1"], c1=b * p["c1"])
        np.testing.assert_allclose(
            transmissibility(ext, FREQ_HZ, dict(values, tissue_k=a, tissue_c=b)),
            transmissibility(base, FREQ_HZ, scaled),
            rtol=1e-9,
        )
        np.testing.assert_array_equal(
            apparent_mass(ext, FREQ_HZ, dict(values, tissue_k=a, tissue_c=b)),
            apparent_mass(base, FREQ_HZ, values),
        )


def test_sensor_resonance_is_a_mass_on_a_spring_and_damper_driven_through_them():
    # the base-excitation transmissibility of a 10 g housing on a mount of k and c, from
    # Newton's law m x'' = k (y - x) + c (y' - x'): x / y = (k + i w c) / (k - w^2 m + i w c)
    m, k, c = 0.010, 3.0e5, 6.0
    f_r, q = np.sqrt(k / m) / (2 * np.pi), np.sqrt(k * m) / c
    f = np.geomspace(10.0, 1e5, 200)
    w = 2 * np.pi * f
    mount = (k + 1j * w * c) / (k - w**2 * m + 1j * w * c)
    ext = extensions.get("sensor_resonance").apply(BASE)
    ratio = transmissibility(ext, f, {"t_res_tr": 1 / f_r, "q_res_tr": q}) / transmissibility(
        BASE, f
    )
    np.testing.assert_allclose(ratio, mount, rtol=1e-10)
    at = transmissibility(ext, [f_r], {"t_res_tr": 1 / f_r, "q_res_tr": q}) / transmissibility(
        BASE, [f_r]
    )
    np.testing.assert_allclose(at, 1 - 1j * q, rtol=1e-12)  # H(f_r) = (1 + i / Q) / (i / Q)
    assert abs(ratio[0] - 1) < 1e-3  # far below: unity
    # far above: -20 dB/dec, the damper's zero against the mass, to (1 + (q f_r / f)^2)^(1/2)
    assert abs(ratio[-1]) == pytest.approx(f_r / (q * f[-1]), rel=1e-2)


def test_sensor_resonance_in_the_denominator_divides_by_the_transfer():
    # a compliant mount of the motion (or reference) accelerometer: the ratio over H, a dip
    ext = extensions.get("sensor_resonance").apply(BASE)
    f_r, q = 900.0, 8.0
    f = np.array([1.0, f_r, 1e5])
    ratio = apparent_mass(ext, f, {"t_res_am": -1 / f_r, "q_res_am": q}) / apparent_mass(BASE, f)
    np.testing.assert_allclose(ratio[1], 1 / (1 - 1j * q), rtol=1e-12)  # 1 / H(f_r)
    assert abs(ratio[0] - 1) < 2e-3
    assert abs(ratio[2]) == pytest.approx(q * 1e5 / f_r, rel=1e-2)  # far above: +20 dB/dec


@pytest.mark.parametrize("t", [1e-6, -1e-6])
def test_sensor_resonance_sides_join_smoothly_at_the_null(t):
    # to leading order both sides are 1 + sign(t) x^2 - i sign(t) x^3 / q, x = f |t|: no jump
    # through t = 0, and no phase linear in f (that would be a delay)
    ext = extensions.get("sensor_resonance").apply(BASE)
    f, q = np.array([200.0, 1000.0]), 5.0
    ratio = transmissibility(ext, f, {"t_res_tr": t, "q_res_tr": q}) / transmissibility(BASE, f)
    x = f * abs(t)
    np.testing.assert_allclose(
        ratio, 1 + np.sign(t) * x**2 - 1j * np.sign(t) * x**3 / q, atol=1e-11
    )


def test_uncancelled_mass_adds_the_mass_to_the_measured_quantities():
    ext = extensions.get("uncancelled_mass").apply(BASE)
    point = {"m_ua": 0.004, "m_uk": -0.01}
    w2 = (2 * np.pi * FREQ_HZ) ** 2
    np.testing.assert_allclose(
        apparent_mass(ext, FREQ_HZ, point) - apparent_mass(BASE, FREQ_HZ), 0.004, rtol=1e-9
    )
    np.testing.assert_allclose(
        dynamic_stiffness(ext, FREQ_HZ, point) - dynamic_stiffness(BASE, FREQ_HZ),
        0.01 * w2,
        rtol=1e-9,
    )
    np.testing.assert_array_equal(
        transmissibility(ext, FREQ_HZ, point), transmissibility(BASE, FREQ_HZ)
    )


def test_over_cancelled_mass_is_an_interface_mass_on_a_lighter_tissue():
    # m_ua < 0 with m_ts gives the same three spectra as m_i = -m_ua with m_ts + m_ua: the
    # equivalence the uncancelled_mass docstring states (the diagnosis must offer both)
    over = extensions.get("uncancelled_mass").apply(BASE)
    interface = extensions.get("interface_mass").apply(BASE)
    m_ts, m_ua = 0.008, -0.002
    for fn in FUNCS.values():
        np.testing.assert_allclose(
            fn(over, FREQ_HZ, {"m_ts": m_ts, "m_ua": m_ua}),
            fn(interface, FREQ_HZ, {"m_ts": m_ts + m_ua, "m_i": -m_ua}),
            rtol=1e-9,
        )


ADMISSIBLE = [m for m in MODULES if hasattr(m, "admissible")] + [
    r for m in MODULES for r in getattr(m, "rivals", ()) if r.admissible is not None
]


@pytest.mark.parametrize("owner", ADMISSIBLE, ids=lambda x: x.name)
def test_an_admissibility_check_accepts_the_null(owner):
    # at its null an extension (or rival) is the base model, which is physical: its
    # admissibility check must not refuse it, or every set holding it would be implausible
    model = owner.apply(BASE)
    assert owner.admissible(model, FREQ_HZ, owner.PARAMETERS.defaults()) == ""


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.name)
def test_exports_are_the_contract_and_what_the_module_defines(module):
    assert module.__all__[: len(extensions.CONTRACT)] == list(extensions.CONTRACT)
    assert len(set(module.__all__)) == len(module.__all__), "a name exported twice"
    assert [n for n in module.__all__ if not hasattr(module, n)] == []
    optional = {"plausible", "channel", "depends", "rivals", "admissible"}
    assert {n for n in optional if hasattr(module, n)} <= set(module.__all__)


def test_rival_parameters_are_named_apart_from_every_candidate_and_the_base():
    # a rival is fitted in place of an effect inside a set that may hold any other candidate:
    # a rival parameter named like a candidate's ("k_mx" of the glove's relaxation) made the
    # set's model define it twice
    taken = set(paper_model().params) | {n for m in MODULES for n in m.PARAMETERS}
    for module in MODULES:
        for rival in getattr(module, "rivals", ()):
            assert not set(rival.PARAMETERS) & taken, (module.name, rival.name)
