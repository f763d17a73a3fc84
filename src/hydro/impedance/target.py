"""Target impedance (thesis eq. 2.4a/b/c) and its exact discretisation.

The three second-order forms differ only in which derivatives of the position reference x_r they
act on (thesis 4.1):

- ``"a"`` (2.4a): ``M ẍ + C ẋ + K (x − x_r) = e_f``, transfer functions (4.2);
- ``"b"`` (2.4b): ``M ẍ + C (ẋ − ẋ_r) + K (x − x_r) = e_f``, transfer functions (4.3);
- ``"c"`` (2.4c): ``M (ẍ − ẍ_r) + C (ẋ − ẋ_r) + K (x − x_r) = e_f``, transfer functions (4.4).

Discretisation (the thesis is silent): both inputs, x_r and the force error e_f, are held constant over
a control period (zero-order hold, as a sampled controller produces them). Between samples ẋ_r = ẍ_r = 0,
so every form reduces to the same homogeneous-coefficient ODE for the deviation y = x − x_r,

    M ÿ + C ẏ + K y = e_f,

which is propagated exactly with the matrix exponential of its 2×2 state matrix (Van Loan's augmented
matrix gives the input column in the same exponential). The forms differ only at the sample instants,
where a step Δ in the held x_r is an impulse in ẋ_r (and a doublet in ẍ_r). Integrating (2.4) across
the instant gives the jump of the state [x, ẋ]:

- (2.4a): none (x_r only enters through the spring);
- (2.4b): ẋ jumps by (C/M)·Δ;
- (2.4c): x jumps by Δ (y = x − x_r is continuous).

This is the step-invariant (ZOH-equivalent) discretisation of (4.2)–(4.4): the sampled response to a
staircase input equals the continuous response at the sample instants, to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FORMS: tuple[str, ...] = ("a", "b", "c")

#: Integer code of each form, as the jitted filter kernel reads it.
FORM_CODE: dict[str, int] = {"a": 0, "b": 1, "c": 2}


def _positive_triplet(name: str, value: ArrayLike, *, allow_zero: bool) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0:
        array = np.full(3, float(array))
    if array.shape != (3,):
        raise ValueError(f"{name} must be a scalar or 3 per-axis values, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    if allow_zero and np.any(array < 0.0):
        raise ValueError(f"{name} must be >= 0 on every axis, got {array.tolist()}")
    if not allow_zero and np.any(array <= 0.0):
        raise ValueError(f"{name} must be > 0 on every axis, got {array.tolist()}")
    return array


@dataclass(frozen=True)
class TargetImpedance:
    """Diagonal per-axis target impedance (2.4): mass ``M`` [kg], damping ``C`` [N·s/m], ``K`` [N/m].

    Axes are the base-frame Cartesian axes [x, y, z]. Build with :meth:`from_mck` or :meth:`from_zeta`
    (C = 2ζ√(MK), thesis 5.12); both validate.
    """

    form: str
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]

    @classmethod
    def from_mck(cls, form: str, M: ArrayLike, C: ArrayLike, K: ArrayLike) -> TargetImpedance:
        """Build from ``form`` and per-axis ``M``, ``C`` > 0 and ``K`` ≥ 0, validated."""
        if form not in FORMS:
            raise ValueError(f"form must be one of {FORMS} (thesis eq. 2.4a/b/c), got {form!r}")
        return cls(
            form=form,
            M=_positive_triplet("M", M, allow_zero=False),
            C=_positive_triplet("C", C, allow_zero=False),
            K=_positive_triplet("K", K, allow_zero=True),
        )

    @classmethod
    def from_zeta(cls, form: str, M: ArrayLike, zeta: ArrayLike, K: ArrayLike) -> TargetImpedance:
        """Build from ``form``, per-axis ``M``, damping ratio ``zeta`` and ``K`` > 0, with C = 2ζ√(MK)."""
        masses = _positive_triplet("M", M, allow_zero=False)
        zetas = _positive_triplet("zeta", zeta, allow_zero=False)
        stiffnesses = _positive_triplet("K", K, allow_zero=False)
        return cls.from_mck(form, masses, 2.0 * zetas * np.sqrt(masses * stiffnesses), stiffnesses)

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> TargetImpedance:
        """From a mapping with ``form``, ``M``, ``K`` and either ``C`` or ``zeta`` (as in impedance.yaml)."""
        unknown = set(values) - {"form", "M", "C", "zeta", "K"}
        if unknown:
            raise ValueError(f"unknown target impedance keys {sorted(unknown)}")
        for key in ("form", "M", "K"):
            if key not in values:
                raise ValueError(f"target impedance needs {key!r}")
        if ("C" in values) == ("zeta" in values):
            raise ValueError("target impedance needs exactly one of 'C' and 'zeta'")
        if "zeta" in values:
            return cls.from_zeta(str(values["form"]), values["M"], values["zeta"], values["K"])
        return cls.from_mck(str(values["form"]), values["M"], values["C"], values["K"])

    @property
    def zeta(self) -> NDArray[np.float64]:
        """Damping ratio per axis, ζ = C / (2√(MK)) (5.12); inf where K = 0."""
        with np.errstate(divide="ignore"):
            return self.C / (2.0 * np.sqrt(self.M * self.K))

    @property
    def natural_frequency(self) -> NDArray[np.float64]:
        """Undamped natural frequency per axis, ω_n = √(K/M) [rad/s] (5.12)."""
        return np.sqrt(self.K / self.M)


def expm(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Matrix exponential by scaling and squaring with a Taylor series (small dense matrices).

    The series is summed to 24 terms after scaling the norm below 0.5, so the truncation error is
    below 0.5²⁴/24! ≈ 1e-31 relative: round-off dominates.
    """
    norm = float(np.max(np.sum(np.abs(a), axis=1)))
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    scaled = a / (2.0**squarings)
    result = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for n in range(1, 25):
        term = term @ scaled / n
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def discretise(target: TargetImpedance, period: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact ZOH transition of ``M ÿ + C ẏ + K y = e_f`` per axis over ``period`` seconds.

    Returns ``(phi, gamma)``, shapes (3, 2, 2) and (3, 2): ``[y, ẏ](k+1) = phi @ [y, ẏ](k) + gamma·e_f(k)``.
    """
    if not (math.isfinite(period) and period > 0.0):
        raise ValueError(f"period must be > 0 s, got {period}")
    phi = np.empty((3, 2, 2))
    gamma = np.empty((3, 2))
    for axis in range(3):
        m, c, k = target.M[axis], target.C[axis], target.K[axis]
        augmented = np.zeros((3, 3))
        augmented[0, 1] = 1.0
        augmented[1, 0] = -k / m
        augmented[1, 1] = -c / m
        augmented[1, 2] = 1.0 / m
        exponential = expm(augmented * period)
        phi[axis] = exponential[:2, :2]
        gamma[axis] = exponential[:2, 2]
    return phi, gamma
