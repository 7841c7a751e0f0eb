"""The lumped-system core against closed forms."""

import numpy as np
import pytest

from app.physics import LumpedSystem, complex_element, spring_damper


def sdof(m=1.2, k=4.0e4, c=35.0):
    return LumpedSystem(
        ("base", "x"), {("x", "x"): m}, (spring_damper("k/c", ("base", "x"), k, c),), "base"
    )


def test_single_dof_base_excitation_matches_closed_form():
    m, k, c = 1.2, 4.0e4, 35.0
    f = np.linspace(0.5, 200, 400)
    w = 2 * np.pi * f
    r = sdof(m, k, c).response(f)
    expected_tr = (k + 1j * w * c) / (k - m * w**2 + 1j * w * c)
    np.testing.assert_allclose(r.transmissibility("x"), expected_tr, rtol=1e-12)
    # apparent mass of a base-driven SDOF: m * TR
    np.testing.assert_allclose(r.apparent_mass, m * expected_tr, rtol=1e-12)


def test_resonance_of_undamped_sdof():
    m, k = 0.5, 2.0e3
    f0 = np.sqrt(k / m) / (2 * np.pi)
    f = np.linspace(0.9 * f0, 1.1 * f0, 2001)
    tr = np.abs(sdof(m, k, 1e-3).response(f).transmissibility("x"))
    assert f[np.argmax(tr)] == pytest.approx(f0, rel=1e-3)


def test_matrix_is_symmetric_and_batched():
    f = np.array([10.0, 20.0])
    k = np.array([[1e3], [2e3], [3e3]])
    s = LumpedSystem(
        ("a", "b", "c"),
        {("a", "a"): 0.1, ("b", "b"): 0.2, ("b", "c"): 0.01, ("c", "c"): 0.3},
        (
            spring_damper("ab", ("a", "b"), k, 1.0),
            spring_damper("bc", ("b", "c"), 500.0, 0.5),
            spring_damper("c0", ("c",), 200.0, 0.1),
        ),
        "a",
    )
    D = s.matrix(2 * np.pi * f)
    assert D.shape == (3, 2, 3, 3)
    np.testing.assert_allclose(D, np.swapaxes(D, -1, -2))
    batched = s.response(f)
    for row in range(3):
        single = LumpedSystem(
            s.dofs, s.mass, (spring_damper("ab", ("a", "b"), k[row, 0], 1.0), *s.elements[1:]), "a"
        ).response(f)
        np.testing.assert_allclose(
            batched.driving_stiffness[row], single.driving_stiffness, rtol=1e-12
        )
        np.testing.assert_allclose(batched.motion[row], single.motion, rtol=1e-12)


def test_frequency_dependent_element_and_weights():
    # a lever: stretch = 2 x; equivalent spring 4 k on x
    f = np.linspace(1, 50, 20)
    w = 2 * np.pi * f
    lever = LumpedSystem(
        ("x",),
        {("x", "x"): 1.0},
        (complex_element("lever", ("x",), lambda om: 100.0 + 0 * om, (2.0,)),),
        "x",
    )
    np.testing.assert_allclose(lever.response(f).driving_stiffness, 400.0 - w**2, rtol=1e-12)


def test_unknown_dof_is_refused():
    with pytest.raises(ValueError, match="unknown DOF"):
        LumpedSystem(("a",), {}, (spring_damper("ab", ("a", "b"), 1.0, 1.0),), "a")
    with pytest.raises(ValueError, match="contact DOF"):
        LumpedSystem(("a",), {}, (), "z")
