"""The outer loop of position-based impedance control (thesis Fig. 4.1) and what it records.

The outer loop is one block per control tick:

    (q, q̇, f, f_r) of sample k ─► force-reference modifier ─► x_r, f_ref (force axis, ch. 5)
                                ─► impedance filter (4.1)  ─► X_d, Ẋ_d, Ẍ_d (base frame, at k+1)
                                ─► IK + Jacobian           ─► Θ_d, Θ̇_d, Θ̈_d  → joint positioners

:class:`ImpedanceController` joins the modifier half (``hydro.modifiers.tick``) and the filter half
(``hydro.impedance.pbic``) of a tick — the same calls the graph's modifier and filter nodes make. It
owns the sign conventions (docs/conventions.md): the tool position p = FK(q) (3.8), the force coordinate
x = −p_z, f ≥ 0 in compression. The two axes without force control follow ``reference`` (base frame; by
default the tool position at reset). With no modifier, all three axes follow ``reference`` and the force
error still acts along z (the interrupted trajectory test, thesis 4.3.3).

Per tick, in the runner (T = ``hydro.base.clock.CONTROL_PERIOD``)::

    controller = ImpedanceController(study_target("force_regulation", regulation_form(name)),
                                     make_modifier(name, target_stiffness=10_000.0), a2=params.a2)
    controller.reset(m.q, m.qd, m.force, f_r)              # once, at switch-on (bumpless)
    sp = controller.step(m.q, m.qd, m.force, f_r)          # every tick, sample k
    u = positioners.step(t, m.q, sp.theta, sp.theta_dot, sp.theta_ddot)

or hand :class:`ImpedanceSetpointSource` to the runner as its set-point source. :class:`ForceRecord` is
what every in-process force loop records per tick (the runner's source and the fused loop alike).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.force_axis import AXIS, SIGN, tool_state
from hydro.impedance.joint_setpoint import JointSetpoint, JointSetpoints
from hydro.impedance.pbic import filter_step, reset_filter
from hydro.impedance.target import TargetImpedance
from hydro.loops.runner import Measurement
from hydro.modifiers.base import Modifier
from hydro.modifiers.tick import modifier_step, reset_modifier
from hydro.plant.unimate import Plant
from hydro.scenario.events import PlateEvent

Vector = NDArray[np.float64]


class ImpedanceController:
    """Modifier + impedance filter + joint set-points at control period ``period`` [s].

    Parameters
    ----------
    target:
        Target impedance (per-axis M, C, K and form).
    modifier:
        Force-reference modifier for the force axis, or None (position reference on all axes).
    a2:
        Shoulder offset of the arm [m] (plant parameter).
    joint_limits:
        Optional (3, 2) joint ranges for clamping the set-points.
    """

    def __init__(
        self,
        target: TargetImpedance,
        modifier: Modifier | None,
        a2: float,
        period: float = CONTROL_PERIOD,
        joint_limits: ArrayLike | None = None,
    ) -> None:
        if modifier is not None and abs(modifier.period - period) > 1e-15:
            raise ValueError(
                f"modifier period {modifier.period} s differs from the control period {period} s"
            )
        self.filter = ImpedanceFilter(target, period)
        self.modifier = modifier
        self.a2 = float(a2)
        self.joint_setpoints = JointSetpoints(a2, joint_limits)
        self.reference: Vector = np.zeros(3)
        self.x_r = float("nan")
        self.f_ref = float("nan")
        self.x_d: Vector = np.full(3, np.nan)

    def tool_state(self, q: ArrayLike, qd: ArrayLike) -> tuple[Vector, Vector]:
        """Tool position p = FK(q) [m] and velocity ṗ = J q̇ [m/s] in the base frame."""
        return tool_state(q, qd, self.a2)

    def reset(
        self, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, reference: ArrayLike | None = None
    ) -> None:
        """Switch on at joint state (q, q̇) with force f and set-point f_r; bumpless (nothing jumps)."""
        p, _ = self.tool_state(q, qd)
        self.reference = p.copy() if reference is None else np.array(reference, dtype=np.float64)
        x_r = None
        if self.modifier is not None:
            reset_modifier(self.modifier, q, qd, f, f_r, self.a2)
        else:
            x_r = self.reference
        reset_filter(self.filter, self.joint_setpoints, q, qd, x_r)

    def swap_modifier(self, modifier: Modifier, q: ArrayLike, qd: ArrayLike, f: float, f_r: float) -> None:
        """Replace the modifier mid-run, handing it the reference in force (bumpless swap)."""
        in_force = None if np.isnan(self.x_r) else self.x_r
        reset_modifier(modifier, q, qd, f, f_r, self.a2, x_r=in_force)
        self.modifier = modifier

    def step(
        self, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, reference: ArrayLike | None = None
    ) -> JointSetpoint:
        """One tick on sample k → the joint set-points for sample k+1.

        ``reference``: base-frame position reference of the free axes (all axes without a modifier) for
        this tick; None keeps the previous one.
        """
        if reference is not None:
            self.reference = np.array(reference, dtype=np.float64)
        x_r, self.x_r, self.f_ref = modifier_step(self.modifier, self.reference, q, qd, f, f_r, self.a2)
        setpoint, self.x_d = filter_step(self.filter, self.joint_setpoints, x_r, self.f_ref, f)
        return setpoint


@dataclass(frozen=True)
class ForceRecord:
    """The force-axis signals of an in-process run, one row per control period k (sample t_k)."""

    f: Vector  #: (n,) measured force, N
    f_ref: Vector  #: (n,) force set-point fed to the filter, N
    x_r: Vector  #: (n,) position reference on the force axis, m
    x_d: Vector  #: (n,) filter output X_d on the force axis, m
    x_e_hat: Vector  #: (n,) plate location estimate, m (NaN without one)
    k_e_hat: Vector  #: (n,) plate stiffness estimate, N/m (NaN without one)
    status: NDArray[np.int64]  #: (n,) joint set-point status bits (clamping)

    @classmethod
    def empty(cls, n: int) -> ForceRecord:
        """Return a record of ``n`` periods: NaN signals, zero status."""
        nan = np.full(n, np.nan)
        return cls(nan.copy(), nan.copy(), nan.copy(), nan.copy(), nan.copy(), nan, np.zeros(n, np.int64))

    def estimates(self, k: int, values: Mapping[str, float]) -> None:
        """Record a modifier's estimates of sample k (the keys it has)."""
        self.x_e_hat[k] = values.get("x_e_hat", np.nan)
        self.k_e_hat[k] = values.get("k_e_hat", np.nan)


class ImpedanceSetpointSource:
    """:class:`ImpedanceController` as the in-process runner's set-point source.

    ``source(k, t_k, measurement) -> (θ_d, θ̇_d, θ̈_d)`` reads ``measurement.q``, ``.qd`` and ``.force`` (the
    plant contract's ``Measurement``), with the force set-point ``f_r[k]`` [N]. The controller is reset
    on the first call (k = 0), so switching on is bumpless. ``references``: (n, 3) base-frame references
    of the free axes (row 0 at the reset, row k at tick k when ``moving``; None: the tool position at the
    reset). ``events`` change the plate of ``plant`` from their sample on. Per tick it records a
    :class:`ForceRecord` (:attr:`record`).
    """

    def __init__(
        self,
        controller: ImpedanceController,
        f_r: ArrayLike,
        references: ArrayLike | None = None,
        *,
        moving: bool = False,
        plant: Plant | None = None,
        events: Sequence[PlateEvent] = (),
    ) -> None:
        self.controller = controller
        self.f_r: Vector = np.asarray(f_r, dtype=np.float64)
        self.references: Vector | None = None if references is None else np.asarray(references, np.float64)
        self.moving = moving
        self.plant = plant
        if events and plant is None:
            raise ValueError("plate events need the plant they change")
        self.events = tuple(events)
        self._pending = list(events)
        self.record = ForceRecord.empty(self.f_r.size)

    def __len__(self) -> int:
        return int(self.f_r.size)

    def __call__(self, k: int, t: float, measurement: Measurement) -> tuple[Vector, Vector, Vector]:
        """Step the controller on sample ``k`` and record it; return (θ_d, θ̇_d, θ̈_d)."""
        c, record = self.controller, self.record
        f = float(measurement.force)
        references = self.references
        if k == 0:
            start = None if references is None else references[0]
            c.reset(measurement.q, measurement.qd, f, float(self.f_r[0]), start)
        while self._pending and self._pending[0].sample <= k:
            assert self.plant is not None
            event = self._pending.pop(0)
            self.plant.set_environment(x_e=event.x_e, k_e=event.k_e, c_e=event.c_e)
        reference = references[k] if self.moving and references is not None else None
        setpoint = c.step(measurement.q, measurement.qd, f, float(self.f_r[k]), reference)
        record.f[k] = f
        record.f_ref[k] = c.f_ref
        record.x_r[k] = c.x_r
        record.x_d[k] = SIGN * c.x_d[AXIS]
        if c.modifier is not None:
            record.estimates(k, c.modifier.estimates())
        record.status[k] = setpoint.status
        return setpoint.theta, setpoint.theta_dot, setpoint.theta_ddot
