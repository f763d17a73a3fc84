"""The simulated Unimate MK-II 2000: a thin validated wrapper around the jitted step loop.

>>> from hydro.plant import Plant, load_params
>>> plant = Plant(load_params(), seed=0)
>>> plant.reset(np.array([0.0, 0.2, 1.28]))
>>> plant.advance(np.array([0.0, 1.5, 0.0]), CONTROL_PERIOD)  # from hydro.base.clock
>>> m = plant.measure()
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from hydro.plant import simulator as sim
from hydro.plant.dynamics import gravity_terms
from hydro.plant.kinematics import forward_kinematics, jacobian
from hydro.plant.params import PlantParams, plate_mass_resolvable


class Measurement:
    """What the driver publishes at one sample (SI units).

    ``q`` is encoder-quantised; ``qd`` is the derivative of the encoder counts through a first-order
    filter of time constant ``sensor.velocity_filter_tau`` (the true velocity when that is 0);
    ``force`` is the single-axis sensor reading (>= 0 in compression, clipped to the sensor range,
    with seeded uniform noise of amplitude ``sensor.noise``); ``effort`` the actuator torque/force
    r·(p_a·A_a - p_b·A_b) per joint (3.15).
    """

    __slots__ = ("_rows", "force", "p_s", "t")

    def __init__(self, rows: np.ndarray, t: float, force: float, p_s: float) -> None:
        self._rows = rows  # (8, 3) from simulator.outputs; the fields are views of its rows
        self.t = t
        self.force = force
        self.p_s = p_s

    @property
    def q(self) -> np.ndarray:
        """The encoder-quantised joint positions [rad, rad, m]."""
        return self._rows[0]  # type: ignore[no-any-return]

    @property
    def qd(self) -> np.ndarray:
        """The joint velocities from the filtered encoder counts [rad/s, rad/s, m/s]."""
        return self._rows[1]  # type: ignore[no-any-return]

    @property
    def effort(self) -> np.ndarray:
        """The actuator torque/force r·(p_a·A_a - p_b·A_b) per joint (3.15) [N·m, N·m, N]."""
        return self._rows[2]  # type: ignore[no-any-return]

    @property
    def p_a(self) -> np.ndarray:
        """The chamber pressures p_a per joint [Pa]."""
        return self._rows[3]  # type: ignore[no-any-return]

    @property
    def p_b(self) -> np.ndarray:
        """The chamber pressures p_b per joint [Pa]."""
        return self._rows[4]  # type: ignore[no-any-return]

    @property
    def x_sp(self) -> np.ndarray:
        """The valve spool positions x_sp per joint [m]."""
        return self._rows[5]  # type: ignore[no-any-return]

    @property
    def u_applied(self) -> np.ndarray:
        """The applied (saturated) valve voltages per joint [V]."""
        return self._rows[6]  # type: ignore[no-any-return]

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name in _MEASUREMENT_FIELDS)
        return f"Measurement({fields})"


_MEASUREMENT_FIELDS = ("t", "q", "qd", "force", "effort", "p_a", "p_b", "p_s", "x_sp", "u_applied")


class Plant:
    """Unimate MK-II 2000 with hydraulics, stick-slip friction, sensors and the plate (thesis ch. 3)."""

    def __init__(self, params: PlantParams, seed: int = 0) -> None:
        self.params = params
        self._globals = sim.pack_globals(params)
        self._joints = sim.pack_joints(params)
        self._links = np.ascontiguousarray(params.links, dtype=float)
        self._rng = np.random.default_rng(seed)
        self._steps: dict[float, int] = {}
        self._work = np.zeros((sim.N_WORK, 3))
        self._state = np.zeros(sim.N_STATE)
        q0 = 0.5 * (params.q_min + params.q_max)
        self.reset(q0)

    # ---------------------------------------------------------------------------------------------
    def reset(self, q0: np.ndarray, qd0: np.ndarray | None = None) -> None:
        """Start at rest at ``q0`` with chamber pressures that hold gravity and any contact force.

        The pressures satisfy p_a·A_a - p_b·A_b = τ/r with p_a + p_b = p_s + p_r (a symmetric valve
        null), so nothing jumps at t = 0. Joints with zero initial velocity start stuck.
        """
        p = self.params
        q = _vector3(q0, "q0")
        qd = np.zeros(3) if qd0 is None else _vector3(qd0, "qd0")
        for i in range(3):
            if not p.q_min[i] <= q[i] <= p.q_max[i]:
                raise ValueError(f"q0[{i}] must be within [{p.q_min[i]}, {p.q_max[i]}], got {q[i]}")
        s = np.zeros(sim.N_STATE)
        s[sim.S_Q : sim.S_Q + 3] = q
        s[sim.S_QD : sim.S_QD + 3] = qd
        s[sim.S_STUCK : sim.S_STUCK + 3] = (qd == 0.0).astype(float)
        s[sim.S_DIR : sim.S_DIR + 3] = np.sign(qd)
        s[sim.S_DQ : sim.S_DQ + 3] = qd * self.params.dt  # as if arriving at q0 with qd0
        for i in range(3):
            s[sim.S_VF + i] = sim.quantise(q[i], p.encoder_resolution[i])
        self._state = s
        self._settle_plate()
        hold = self._holding_torque()
        for i in range(3):
            force = hold[i] / p.moment_arm[i]
            a_a, a_b = p.area_a[i], p.area_b[i]
            p_a = (force + a_b * (p.p_s + p.p_r)) / (a_a + a_b)
            p_b = p.p_s + p.p_r - p_a
            if not (p.p_r <= p_a <= p.p_s and p.p_r <= p_b <= p.p_s):
                raise ValueError(f"q0: joint_{i + 1} load {hold[i]:.1f} exceeds what the supply can hold")
            s[sim.S_PA + i], s[sim.S_PB + i] = p_a, p_b

    def _settle_plate(self) -> None:
        g, s = self._globals, self._state
        s[sim.S_W] = s[sim.S_WD] = 0.0
        if g[sim.G_KS] > 0.0:
            position = forward_kinematics(s[sim.S_Q : sim.S_Q + 3].copy(), g[sim.G_A2])
            pen = -float(g[sim.G_NX : sim.G_NZ + 1] @ position) - g[sim.G_XE]
            if pen > 0.0:
                s[sim.S_W] = g[sim.G_KS] * pen / (g[sim.G_KS] + g[sim.G_KE])

    def _holding_torque(self) -> np.ndarray:
        """Actuator torques that balance gravity and the contact force at rest."""
        g, s, p = self._globals, self._state, self.params
        q = s[sim.S_Q : sim.S_Q + 3].copy()
        position = forward_kinematics(q, p.a2)
        jac = jacobian(q, p.a2)
        f_n, _, _ = sim.contact(s, g, position, np.zeros(3))
        grav = gravity_terms(q, p.a2, p.d2, self._links, p.g)
        result: np.ndarray = grav - f_n * (jac.T @ g[sim.G_NX : sim.G_NZ + 1])
        return result

    # ---------------------------------------------------------------------------------------------
    def advance(self, u: np.ndarray, duration: float) -> None:
        """Hold valve voltages ``u`` (saturated at ±u_max inside) for ``duration`` seconds.

        ``duration`` must be a whole number of integrator steps ``params.dt``.
        """
        n = self._steps.get(duration)
        if n is None:
            n = self._steps[duration] = self.params.steps_in(duration)
        volts = u if type(u) is np.ndarray and u.dtype == np.float64 and u.shape == (3,) else _vector3(u, "u")
        if not sim.advance_steps(self._state, volts, n, self._globals, self._joints, self._links, self._work):
            raise ValueError(f"u must be 3 finite numbers, got {u!r}")

    def measure(self) -> Measurement:
        """Sample the sensors (encoders, force sensor, pressures) at the current time."""
        rows = sim.outputs(self._state, self._globals, self._joints)
        t, reading, p_s = rows[7].tolist()
        p = self.params
        noisy = p.sensor_noise > 0.0
        draw = float(self._rng.uniform(-p.sensor_noise, p.sensor_noise)) if noisy else 0.0
        return Measurement(rows, t, sim.sensor_force(reading, draw, noisy, p.sensor_range), p_s)

    def noise_draws(self, n: int) -> np.ndarray:
        """Return the sensor-noise draws of the next ``n`` :meth:`measure` calls, drawn now.

        Zeros without noise. A compiled loop that samples the sensors itself adds draw k to its sample k,
        and the generator ends where those ``n`` calls would have left it (numpy draws a batch as it draws
        one by one).
        """
        amplitude = self.params.sensor_noise
        if amplitude > 0.0:
            return np.asarray(self._rng.uniform(-amplitude, amplitude, size=n), dtype=np.float64)
        return np.zeros(n)

    def globals_after(self, changes: Sequence[Mapping[str, float]]) -> list[np.ndarray]:
        """Return the packed plate parameters after each of ``changes``, the plant left as it was.

        Each change gives new ``x_e``, ``k_e``, ``c_e`` by key, applied in order and validated as
        :meth:`set_environment` validates them; for a compiled loop that switches the plate itself at the
        events' samples.
        """
        start = self._globals
        tables = []
        try:
            for change in changes:
                self.set_environment(x_e=change.get("x_e"), k_e=change.get("k_e"), c_e=change.get("c_e"))
                tables.append(self._globals)
        finally:
            self._globals = start
        return tables

    @property
    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The live arrays (state, globals, joints, links, work) of the simulator.

        They are the arrays as :func:`hydro.plant.simulator.advance_steps` reads them (a compiled loop
        advances ``state`` in place).
        """
        return self._state, self._globals, self._joints, self._links, self._work

    def set_globals(self, g: np.ndarray) -> None:
        """Adopt a table of :meth:`globals_after` (what the compiled loop ended on)."""
        self._globals = g

    def set_environment(
        self,
        x_e: float | None = None,
        k_e: float | None = None,
        c_e: float | None = None,
        m_e: float | None = None,
        normal: np.ndarray | None = None,
    ) -> None:
        """Change the plate between steps (location x_e, stiffness, damping, mass, unit normal)."""
        g = self._globals.copy()
        for name, value, index, positive in (
            ("x_e", x_e, sim.G_XE, False),
            ("k_e", k_e, sim.G_KE, True),
            ("c_e", c_e, sim.G_CE, True),
            ("m_e", m_e, sim.G_ME, True),
        ):
            if value is None:
                continue
            number = float(value)
            if not math.isfinite(number) or (positive and number < 0.0):
                raise ValueError(f"{name} must be {'>= 0' if positive else 'finite'}, got {value}")
            g[index] = number
        if normal is not None:
            n = _vector3(normal, "normal")
            if abs(float(np.linalg.norm(n)) - 1.0) > 1e-9:
                raise ValueError(f"normal must be a unit vector, got {n.tolist()}")
            g[sim.G_NX : sim.G_NZ + 1] = n
        if g[sim.G_ME] > 0.0 and g[sim.G_KS] == 0.0:
            raise ValueError("m_e > 0 needs a compliant sensor (sensor.k_s > 0)")
        resolvable, rule = plate_mass_resolvable(g[sim.G_ME], g[sim.G_KS], g[sim.G_KE], self.params.dt)
        if not resolvable:
            raise ValueError(f"m_e {rule}")
        self._globals = g

    # ---------------------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The simulated time [s]: integrator steps × ``dt``."""
        return float(self._state[sim.S_STEP]) * self.params.dt

    @property
    def true_state(self) -> np.ndarray:
        """Copy of the full state vector (layout ``hydro.plant.simulator.S_*``: q, q̇, p_a, p_b, x_sp, …)."""
        return self._state.copy()

    @property
    def supply_pressure(self) -> float:
        """The supply pressure now, ripple included [Pa]."""
        p = self.params
        return p.p_s + p.ripple_amplitude * math.sin(2.0 * math.pi * p.ripple_frequency * self.time)

    def tool_position(self) -> np.ndarray:
        """True (unquantised) tool position [x, y, z] in the base frame, forward kinematics (3.8)."""
        result: np.ndarray = forward_kinematics(self._state[sim.S_Q : sim.S_Q + 3].copy(), self.params.a2)
        return result


def _vector3(value: np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return array.copy()
