"""General linear lumped systems: dynamic stiffness matrix, driving point, transmissibility.

A system has degrees of freedom (DOFs) with a full, symmetric mass matrix, and elements whose
stretch is a weighted sum of DOF motions (``u . q``; a spring between two DOFs has weights
``(+1, -1)``, one to ground a single weight). Each element has a complex dynamic stiffness
``k(omega)`` that may depend on frequency (spring ``k``, dashpot ``i omega c``, any law). With
harmonic motion ``q e^{+i omega t}`` the equations read ``D(omega) q = f`` with

    D(omega) = sum_e k_e(omega) u_e u_e^T - omega^2 M.

One DOF, the *contact*, is driven with motion ``y``. Eliminating the interior DOFs gives the
driving-point dynamic stiffness (Schur complement) ``S = D_cc - D_ci D_ii^-1 D_ic`` (force / contact
displacement), the apparent mass ``-S / omega^2`` and the motion of every DOF per unit contact
motion ``q_i / y = -D_ii^-1 D_ic``. Every quantity is computed for all frequencies (and all
parameter sets of a sweep, as leading batch dimensions) with one stacked ``numpy.linalg.solve``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Element",
    "LumpedSystem",
    "SystemResponse",
    "complex_element",
    "spring_damper",
]

StiffnessLaw = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Element:
    """A linear element acting on the stretch ``sum(w * q[dof])``.

    Parameters
    ----------
    name : str
        Label (``k1/c1``).
    dofs : tuple of str
        DOF names the stretch depends on (one for an element to ground).
    weights : tuple of float
        Weight of each DOF in the stretch (``(1, -1)`` for a relative stretch).
    stiffness : callable
        ``stiffness(omega)`` -> complex dynamic stiffness [N/m or N*m/rad], ``omega`` in rad/s,
        broadcastable against parameter batches.
    """

    name: str
    dofs: tuple[str, ...]
    weights: tuple[float, ...]
    stiffness: StiffnessLaw


def spring_damper(name: str, dofs: Sequence[str], k, c, weights=None) -> Element:
    """Return a Kelvin-Voigt element ``k + i omega c`` on the given DOFs.

    Parameters
    ----------
    name : str
        Label.
    dofs : sequence of str
        One DOF (element to ground) or two (relative stretch ``q0 - q1``).
    k : float or ndarray
        Stiffness [N/m or N*m/rad].
    c : float or ndarray
        Viscous damping [N*s/m or N*m*s/rad].
    weights : sequence of float, optional
        Stretch weights; default ``(1,)`` or ``(1, -1)``.
    """
    return complex_element(name, dofs, lambda omega: k + 1j * omega * c, weights)


def complex_element(name: str, dofs: Sequence[str], law: StiffnessLaw, weights=None) -> Element:
    """Return an element with an arbitrary complex, frequency-dependent stiffness law."""
    dofs = tuple(dofs)
    if weights is None:
        weights = (1.0,) if len(dofs) == 1 else (1.0, -1.0)
    weights = tuple(float(w) for w in weights)
    if len(weights) != len(dofs):
        raise ValueError(f"element {name}: {len(dofs)} DOFs but {len(weights)} weights")
    return Element(name, dofs, weights, law)


@dataclass(frozen=True)
class SystemResponse:
    """Driving-point and transfer response of a lumped system, per unit contact motion.

    Attributes
    ----------
    freq_hz : ndarray
        Frequency [Hz], shape ``(nf,)``.
    dofs : tuple of str
        DOF names, in the order of the last axis of `motion`.
    contact : str
        The driven DOF.
    driving_stiffness : ndarray
        Driving-point dynamic stiffness F / y [N/m], shape ``batch + (nf,)``.
    motion : ndarray or None
        Motion of every DOF per unit contact motion, shape ``batch + (nf, ndof)``; None when
        only the driving point was solved.
    """

    freq_hz: np.ndarray
    dofs: tuple[str, ...]
    contact: str
    driving_stiffness: np.ndarray
    motion: np.ndarray | None

    @property
    def omega(self) -> np.ndarray:
        """Angular frequency [rad/s]."""
        return 2 * np.pi * self.freq_hz

    @property
    def apparent_mass(self) -> np.ndarray:
        """Driving-point apparent mass F / a = -S / omega^2 [kg]."""
        return -self.driving_stiffness / self.omega**2

    def transmissibility(self, dof: str) -> np.ndarray:
        """Motion of `dof` per unit contact motion [1]."""
        if self.motion is None:
            raise ValueError("this response was solved for the driving point only")
        return self.motion[..., self.dofs.index(dof)]


@dataclass(frozen=True)
class LumpedSystem:
    """A linear lumped-parameter system driven in motion at one DOF.

    Parameters
    ----------
    dofs : tuple of str
        DOF names.
    mass : mapping
        ``{(dof_a, dof_b): value}`` mass-matrix entries [kg, kg*m, kg*m^2]; off-diagonal entries
        are given once and mirrored. Values may be arrays for parameter sweeps.
    elements : tuple of Element
        Springs, dampers and general complex elements.
    contact : str
        The driven DOF.
    """

    dofs: tuple[str, ...]
    mass: Mapping[tuple[str, str], object]
    elements: tuple[Element, ...]
    contact: str

    #: Matrices per stacked solve.
    CHUNK = 8192

    def __post_init__(self) -> None:
        known = set(self.dofs)
        if len(known) != len(self.dofs):
            raise ValueError(f"duplicate DOF names in {self.dofs}")
        if self.contact not in known:
            raise ValueError(f"contact DOF {self.contact!r} is not one of {self.dofs}")
        for a, b in self.mass:
            if a not in known or b not in known:
                raise ValueError(f"mass entry ({a}, {b}) names an unknown DOF")
        for e in self.elements:
            missing = set(e.dofs) - known
            if missing:
                raise ValueError(f"element {e.name} names unknown DOF(s) {sorted(missing)}")

    def with_changes(
        self,
        dofs: Sequence[str] = (),
        mass: Mapping[tuple[str, str], object] | None = None,
        elements: Sequence[Element] = (),
        remove: Sequence[str] = (),
    ) -> LumpedSystem:
        """Return a copy with DOFs, mass entries and elements added (mass entries summed).

        Elements whose name is in `remove` are dropped first.
        """
        new_mass = dict(self.mass)
        for key, value in (mass or {}).items():
            new_mass[key] = new_mass[key] + value if key in new_mass else value
        kept = tuple(e for e in self.elements if e.name not in set(remove))
        return LumpedSystem((*self.dofs, *dofs), new_mass, (*kept, *elements), self.contact)

    def _entries(self, omega: np.ndarray):
        """Return the batch shape and the list of ``(i, j, value)`` contributions to D."""
        index = {name: i for i, name in enumerate(self.dofs)}
        w2 = omega**2
        entries = []
        for (a, b), m in self.mass.items():
            i, j = index[a], index[b]
            entries.append((i, j, -w2 * np.asarray(m, dtype=float)))
        for e in self.elements:
            k = np.asarray(e.stiffness(omega))
            idx = [index[d] for d in e.dofs]
            for i, wi in zip(idx, e.weights, strict=True):
                for j, wj in zip(idx, e.weights, strict=True):
                    if j >= i:
                        entries.append((i, j, k if wi * wj == 1 else (wi * wj) * k))
        shape = np.broadcast_shapes(omega.shape, *(np.shape(v) for _, _, v in entries))
        return shape, entries

    @staticmethod
    def _assemble(n: int, shape: tuple, entries, rows: slice) -> np.ndarray:
        """Assemble D for rows `rows` of the leading batch axis, shape ``(r, ...) + (n, n)``."""
        D = np.zeros(shape + (n, n), dtype=complex)
        for i, j, v in entries:
            block = v[rows] if v.ndim == len(shape) and v.shape[0] != 1 else v
            D[..., i, j] += block
            if i != j:
                D[..., j, i] += block
        return D

    def matrix(self, omega: np.ndarray) -> np.ndarray:
        """Return the dynamic stiffness matrix D(omega), shape ``batch + (nf, n, n)``.

        Parameters
        ----------
        omega : ndarray
            Angular frequency [rad/s], shape ``(nf,)``.
        """
        shape, entries = self._entries(np.asarray(omega, dtype=float))
        full = [(i, j, np.broadcast_to(v, shape)) for i, j, v in entries]
        return self._assemble(len(self.dofs), shape, full, slice(None))

    def response(self, freq_hz: np.ndarray, motion: bool = True) -> SystemResponse:
        """Solve for the driving-point stiffness and the motion of every DOF.

        The batch (parameter sets x frequencies) is processed in chunks of about `CHUNK`
        matrices along its leading axis, so that each stacked solve works on cache-sized arrays.

        Parameters
        ----------
        freq_hz : ndarray
            Frequency [Hz], shape ``(nf,)``.
        motion : bool
            Also return the motion of every DOF (False: driving point only, `motion` is None).
        """
        freq_hz = np.asarray(freq_hz, dtype=float)
        omega = 2 * np.pi * freq_hz
        # put the contact first so that the interior blocks are plain slices
        c = self.dofs.index(self.contact)
        order = [c, *(i for i in range(len(self.dofs)) if i != c)]
        where = {old: new for new, old in enumerate(order)}
        shape, entries = self._entries(omega)
        full = []
        for i, j, v in entries:
            a, b = sorted((where[i], where[j]))
            full.append((a, b, np.broadcast_to(v, shape)))
        n = len(self.dofs)
        schur = np.empty(shape, dtype=complex)
        moved = np.empty(shape + (n,), dtype=complex) if motion else None
        per_row = int(np.prod(shape[1:]))
        step = max(1, self.CHUNK // per_row)
        for start in range(0, shape[0], step):
            rows = slice(start, min(start + step, shape[0]))
            D = self._assemble(n, (rows.stop - rows.start, *shape[1:]), full, rows)
            if n == 1:
                schur[rows] = D[..., 0, 0]
                if motion:
                    moved[rows] = 1.0
                continue
            x = np.linalg.solve(D[..., 1:, 1:], -D[..., 1:, :1])[..., 0]
            schur[rows] = D[..., 0, 0] + np.einsum("...j,...j->...", D[..., 0, 1:], x)
            if motion:
                moved[rows, ..., 0] = 1.0
                moved[rows, ..., 1:] = x
        if motion:
            moved = moved[..., np.argsort(order)]
        return SystemResponse(freq_hz, tuple(self.dofs), self.contact, schur, moved)
