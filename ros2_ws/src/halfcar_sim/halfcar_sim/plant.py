"""The half-car plant of the paper: eq. (1), states eq. (3)-(4), forces eq. (31).

Pure Python, no ROS. States x = [y_c, y_c_dot, phi, phi_dot, y_1, y_1_dot, y_2, y_2_dot]
(x1 ... x8 of the paper), deviations from static equilibrium, SI units. The road input of
one wheel is (elevation [m], vertical velocity [m/s]); a ``RoadSample`` holds both wheels.

Forces (eq. (31) and the text before eq. (26)):
    spring   F_s = k1*dy + kn*dy^3
    damper   F_d = b_e*dy_dot if dy_dot > 0 (extension) else b_c*dy_dot (compression)
    tyre     F_t = k2*(y_wheel - y_road),  F_b = b2*(y_wheel_dot - y_road_dot)
with the deflections of eq. (7): dy_f = y_c + a*sin(phi) - y_1, dy_r = y_c - b*sin(phi) - y_2.
The real components of ``halfcar_sim.components`` (one-sided tyres, measured curves, bump stops)
replace or add to these when a plant is built with them; without them the numbers are the paper's
model bit for bit.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np
from suspension_common.jit import BACKEND, kernel
from suspension_common.vehicle import STATE_NAMES, VehicleParams  # noqa: F401 (STATE_NAMES: re-exported)

from .components import PAPER, PlantComponents


class RoadSample(NamedTuple):
    """Road input of both wheels at one instant."""

    front_elevation: float   # [m] y_o1
    front_velocity: float    # [m/s] d(y_o1)/dt
    rear_elevation: float    # [m] y_o2
    rear_velocity: float     # [m/s] d(y_o2)/dt


FLAT_ROAD = RoadSample(0.0, 0.0, 0.0, 0.0)


# The plant's parameters are the vehicle's (suspension_common.vehicle: Table 2 there, once).
HalfCarParams = VehicleParams


class PlantOutputs(NamedTuple):
    """Ground-truth quantities of the plant at one instant (SI units)."""

    heave_accel: float            # [m/s^2]
    pitch_accel: float            # [rad/s^2]
    front_deflection: float       # [m] eq. (7)
    rear_deflection: float        # [m]
    front_deflection_rate: float  # [m/s]
    rear_deflection_rate: float   # [m/s]
    front_tyre_load: float        # [N] Z_f = F_tf + F_bf (one-sided tyre in the air: F_static)
    rear_tyre_load: float         # [N] Z_r = F_tr + F_br
    front_spring_force: float     # [N] suspension spring, positive pulling body and wheel together
    rear_spring_force: float      # [N]
    front_damper_force: float     # [N] suspension damper, same sign convention
    rear_damper_force: float      # [N]
    front_bump_stop_force: float  # [N] bump stop (0 within its clearance), same sign convention
    rear_bump_stop_force: float   # [N]
    front_contact: float          # 1.0 when the total tyre force F_static - Z_f is > 0, else 0.0
    rear_contact: float           # 1.0 when F_static - Z_r > 0, else 0.0


class HalfCar:
    """The plant: state derivative, RK4 step and ground-truth outputs for fixed parameters."""

    def __init__(self, params: HalfCarParams | None = None, components: PlantComponents = PAPER):
        self.params = params if params is not None else HalfCarParams()
        self.components = components
        p = self.params
        # The constants of the kernels, one tuple of floats (a numba UniTuple): Table 2's, the static
        # loads eq. (6), then the components' switches and bump-stop constants.
        self._c = tuple(float(v) for v in (
            1.0 / p.M, 1.0 / p.I, 1.0 / p.m_f, 1.0 / p.m_r, p.k_f1, p.k_r1, p.k_nf1, p.k_nr1,
            p.k_f2, p.k_r2, p.b_f2, p.b_r2, p.b_e, p.b_c, p.a, p.b, *p.static_loads(),
            *components.kernel_constants()))
        st, dt = components.tables()
        # Plain Python indexes lists faster than numpy arrays; numba wants the arrays.
        self._st, self._dt = (st, dt) if BACKEND == 'numba' else (st.tolist(), dt.tolist())
        # Without curves the kernels take no tables (unboxing two arrays costs a call about 0.6 us).
        self._tables = components.spring_curve is not None or components.damper_curve is not None
        # Compile (or load from numba's cache) now, not in the first step of a real-time run.
        zero = (0.0,) * 8
        self.step(zero, 0.0, 0.0, zero[:4], zero[:4], 1e-3)
        self.outputs(zero, 0.0, 0.0, zero[:4])

    def derivative(self, x: Sequence[float], u1: float, u2: float, road: Sequence[float]) -> tuple:
        """dx/dt of eq. (3)-(4) for actuator forces u1, u2 [N] and road (yo1, yo1', yo2, yo2')."""
        if not self._tables:
            return _derivative_nt(self._c, x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], float(u1), float(u2),
                                  road[0], road[1], road[2], road[3])
        return _derivative(self._c, self._st, self._dt, x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], float(u1),
                           float(u2),
                           road[0], road[1], road[2], road[3])

    def step(self, x: Sequence[float], u1: float, u2: float, road0: Sequence[float],
             road1: Sequence[float], dt: float) -> tuple:
        """One classical RK4 step of length dt [s], the forces u1, u2 held over the step.

        The road is given at the two ends of the step; the midpoint value the integrator
        needs comes from the cubic Hermite interpolant of (elevation, velocity) at the ends
        (``hermite_midpoint``), so the plant needs road samples only on its own time grid
        (ROS graph and in-process runs see the same numbers). Returns the new state as a
        tuple of floats.
        """
        if not self._tables:
            return _rk4_step_nt(self._c, _floats8(x), float(u1), float(u2), _floats4(road0), _floats4(road1),
                                float(dt))
        return _rk4_step(self._c, self._st, self._dt, _floats8(x), float(u1), float(u2), _floats4(road0),
                         _floats4(road1), float(dt))

    def outputs(self, x: Sequence[float], u1: float, u2: float, road: Sequence[float]) -> PlantOutputs:
        """Accelerations, deflections eq. (7), dynamic tyre loads eq. (5), the component forces and the
        tyres' contact at one instant."""
        if not self._tables:
            return PlantOutputs._make(_outputs_nt(self._c, _floats8(x), float(u1), float(u2), _floats4(road)))
        return PlantOutputs._make(_outputs(self._c, self._st, self._dt, _floats8(x), float(u1), float(u2),
                                           _floats4(road)))

    # --- linear model about the static equilibrium (b_e = b_c assumed for the damping) ---
    def linear_matrices(self, damping: float | None = None):
        """Mass, damping and stiffness matrices (M, C, K) of the linearised plant.

        Coordinates q = [y_c, phi, y_1, y_2]. ``damping`` is the suspension damper
        coefficient used for both directions (default: the mean of b_e and b_c).
        """
        p = self.params
        bs = 0.5 * (p.b_e + p.b_c) if damping is None else damping
        a, b = p.a, p.b
        mass = np.diag([p.M, p.I, p.m_f, p.m_r])

        def suspension(kf, kr):
            return np.array([
                [kf + kr, a * kf - b * kr, -kf, -kr],
                [a * kf - b * kr, a * a * kf + b * b * kr, -a * kf, b * kr],
                [-kf, -a * kf, kf, 0.0],
                [-kr, b * kr, 0.0, kr]])

        stiff = suspension(p.k_f1, p.k_r1) + np.diag([0.0, 0.0, p.k_f2, p.k_r2])
        damp = suspension(bs, bs) + np.diag([0.0, 0.0, p.b_f2, p.b_r2])
        return mass, damp, stiff

    def undamped_natural_frequencies(self) -> np.ndarray:
        """Natural frequencies [Hz] of the linearised, undamped plant, ascending."""
        import scipy.linalg
        mass, _, stiff = self.linear_matrices()
        w2 = scipy.linalg.eigh(stiff, mass, eigvals_only=True)
        return np.sqrt(w2) / (2.0 * math.pi)


def hermite_midpoint(r0: Sequence[float], r1: Sequence[float], dt: float) -> RoadSample:
    """Midpoint of the cubic Hermite interpolant through (z0, z0') and (z1, z1') over dt."""
    return RoadSample(*_hermite_midpoint(_floats4(r0), _floats4(r1), float(dt)))


# --- kernels: plain scalar code on tuples of floats, compiled by numba when available -------
# (suspension_common.jit; the same code runs uncompiled with SUSPENSION_JIT=0).

def _floats(v, n: int, what: str):
    """A tuple passes as it is (the hot path: the stepper's own floats); anything else becomes
    a tuple of n floats (``what`` names it in the error)."""
    if type(v) is tuple:
        return v
    v = tuple(map(float, v))
    if len(v) != n:
        raise ValueError(f'{what} has {n} values, got {len(v)}')
    return v


def _floats8(x):
    return _floats(x, 8, 'a half-car state')


def _floats4(r):
    return _floats(r, 4, "a road input (yo1, yo1', yo2, yo2')")


# A state component below this magnitude (SI) is set to zero after each step. After a
# single bump on an otherwise flat road the motion decays exponentially; left alone it
# runs into subnormal floats (the cubic spring terms first, below 1e-103), which x86
# computes some hundred times slower: a 1000 s run took twice the time per step of a
# 100 s one. 1e-100 m, rad or m/s is zero for any purpose, and its cube is still normal.
FLUSH_BELOW = 1e-100


@kernel
def _flush(v):
    return v if (v > FLUSH_BELOW or v < -FLUSH_BELOW) else 0.0


@kernel
def _curve(t, row, v):
    """A curve table (components.Curve.table) at v: PCHIP between knots, straight lines past the ends;
    ``row`` 1 front, 3 rear (values there, slopes in the next row)."""
    xs, y, d = t[0], t[row], t[row + 1]
    n = len(xs)
    if v <= xs[0]:
        return y[0] + d[0] * (v - xs[0])
    if v >= xs[n - 1]:
        return y[n - 1] + d[n - 1] * (v - xs[n - 1])
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= v:
            lo = mid
        else:
            hi = mid
    h = xs[hi] - xs[lo]
    s = (v - xs[lo]) / h
    s1 = 1.0 - s
    return (1.0 + 2.0 * s) * s1 * s1 * y[lo] + s * s1 * s1 * h * d[lo] + s * s * (3.0 - 2.0 * s) * y[hi] \
        - s * s * s1 * h * d[hi]


@kernel
def _bump(c, dy):
    """The bump stop's force beyond +-clearance c[21]: sign(dy) k (|dy| - clearance)^n."""
    e = abs(dy) - c[21]
    if e > 0.0:
        f = c[22] * e ** c[23]
        return f if dy > 0.0 else -f
    return 0.0


@kernel
def _forces(c, st, dt, x1, x2, x3, x4, x5, x6, x7, x8, r0, r1, r2, r3):
    """Deflections eq. (7), their rates, suspension forces and tyre loads eq. (31), then the component
    forces (spring, damper, bump stop per axle) and the contact of each tyre (1.0 / 0.0)."""
    kf1, kr1, knf, knr, kf2, kr2, bf2, br2, be, bc, a, b = (c[4], c[5], c[6], c[7], c[8], c[9], c[10],
                                                          c[11], c[12], c[13], c[14], c[15])
    s3 = math.sin(x3)
    c3 = math.cos(x3)
    dyf = x1 + a * s3 - x5
    dyr = x1 - b * s3 - x7
    dyf_d = x2 + a * x4 * c3 - x6
    dyr_d = x2 - b * x4 * c3 - x8
    if c[19] > 0.5:
        sf, sr = _curve(st, 1, dyf), _curve(st, 3, dyr)
    else:
        sf = kf1 * dyf + knf * dyf * dyf * dyf
        sr = kr1 * dyr + knr * dyr * dyr * dyr
    if c[20] > 0.5:
        df, dr = _curve(dt, 1, dyf_d), _curve(dt, 3, dyr_d)
    else:
        df = (be if dyf_d > 0.0 else bc) * dyf_d
        dr = (be if dyr_d > 0.0 else bc) * dyr_d
    ff = sf + df
    fr = sr + dr
    bsf, bsr = _bump(c, dyf), _bump(c, dyr)
    if bsf != 0.0:
        ff = ff + bsf
    if bsr != 0.0:
        fr = fr + bsr
    ztf = kf2 * (x5 - r0) + bf2 * (x6 - r1)
    ztr = kr2 * (x7 - r2) + br2 * (x8 - r3)
    cf = 1.0 if ztf < c[16] else 0.0        # the total tyre force F_static - Z is > 0
    cr = 1.0 if ztr < c[17] else 0.0
    if c[18] > 0.5:                          # one-sided: a tyre in the air carries nothing (Z = F_static)
        if cf == 0.0:
            ztf = c[16]
        if cr == 0.0:
            ztr = c[17]
    return dyf, dyr, dyf_d, dyr_d, ff, fr, ztf, ztr, sf, sr, df, dr, bsf, bsr, cf, cr


@kernel
def _derivative(c, st, dt, x1, x2, x3, x4, x5, x6, x7, x8, u1, u2, r0, r1, r2, r3):
    f = _forces(c, st, dt, x1, x2, x3, x4, x5, x6, x7, x8, r0, r1, r2, r3)
    ff, fr, ztf, ztr = f[4], f[5], f[6], f[7]
    a, b = c[14], c[15]
    return (x2,
            c[0] * (-ff - fr + u1 + u2),
            x4,
            c[1] * (-a * ff + b * fr + a * u1 - b * u2),
            x6,
            c[2] * (ff - ztf - u1),
            x8,
            c[3] * (fr - ztr - u2))


@kernel
def _hermite_midpoint(r0, r1, dt):
    z0f, v0f, z0r, v0r = r0
    z1f, v1f, z1r, v1r = r1
    return (0.5 * (z0f + z1f) + dt * (v0f - v1f) / 8.0,
            1.5 * (z1f - z0f) / dt - 0.25 * (v0f + v1f),
            0.5 * (z0r + z1r) + dt * (v0r - v1r) / 8.0,
            1.5 * (z1r - z0r) / dt - 0.25 * (v0r + v1r))


@kernel
def _rk4_step(c, st, dtab, x, u1, u2, r0, r1, dt):
    if c[18] < 0.5:         # two-sided tyres: the forces are continuous in the state, one RK4 step
        return _rk4(c, st, dtab, x, u1, u2, r0, _hermite_midpoint(r0, r1, dt), r1, dt)
    return _rk4_contact(c, st, dtab, x, u1, u2, r0, r1, dt)


@kernel
def _hermite_at(r0, r1, dt, s):
    """The road's cubic Hermite interpolant (elevation, velocity per wheel) at the fraction s of the step."""
    s2 = s * s
    s3 = s2 * s
    h00, h10, h01, h11 = 2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2
    g00, g10, g01, g11 = 6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s
    return (h00 * r0[0] + h10 * dt * r0[1] + h01 * r1[0] + h11 * dt * r1[1],
            (g00 * r0[0] + g01 * r1[0]) / dt + g10 * r0[1] + g11 * r1[1],
            h00 * r0[2] + h10 * dt * r0[3] + h01 * r1[2] + h11 * dt * r1[3],
            (g00 * r0[2] + g01 * r1[2]) / dt + g10 * r0[3] + g11 * r1[3])


@kernel
def _normal(c, x, r):
    """The total tyre forces F_static - Z of both wheels [N] (> 0: in contact)."""
    return (c[16] - c[8] * (x[4] - r[0]) - c[10] * (x[5] - r[1]),
            c[17] - c[9] * (x[6] - r[2]) - c[11] * (x[7] - r[3]))


@kernel
def _rk4_contact(c, st, dtab, x, u1, u2, r0, r1, dt):
    """RK4 over a step in which a one-sided tyre may land or lift off: where the total tyre force changes
    sign over the step, the step is split at the crossing (located by linear interpolation of the force
    between the ends) and each part integrated on its own side of the switch, so that RK4 never straddles
    the kink (at most three splits per step)."""
    s0 = 0.0
    xa = x
    ra = r0
    for _ in range(3):
        xb = _rk4(c, st, dtab, xa, u1, u2, ra, _hermite_at(r0, r1, dt, 0.5 * (s0 + 1.0)), r1, (1.0 - s0) * dt)
        na = _normal(c, xa, ra)
        nb = _normal(c, xb, r1)
        theta = 2.0
        for i in range(2):
            if (na[i] > 0.0) != (nb[i] > 0.0):
                th = na[i] / (na[i] - nb[i])
                if th < theta:
                    theta = th
        if theta > 1.0 or theta * (1.0 - s0) < 1e-6:
            return xb
        s1 = s0 + theta * (1.0 - s0)
        rs = _hermite_at(r0, r1, dt, s1)
        xa = _rk4(c, st, dtab, xa, u1, u2, ra, _hermite_at(r0, r1, dt, 0.5 * (s0 + s1)), rs, (s1 - s0) * dt)
        s0 = s1
        ra = rs
    return _rk4(c, st, dtab, xa, u1, u2, ra, _hermite_at(r0, r1, dt, 0.5 * (s0 + 1.0)), r1, (1.0 - s0) * dt)


@kernel
def _rk4(c, st, dtab, x, u1, u2, r0, rm, r1, dt):
    """One classical RK4 step of length dt with the road at its start, middle and end."""
    m0, m1, m2, m3 = rm
    x1, x2, x3, x4, x5, x6, x7, x8 = x
    h = 0.5 * dt
    k1 = _derivative(c, st, dtab, x1, x2, x3, x4, x5, x6, x7, x8, u1, u2, r0[0], r0[1], r0[2], r0[3])
    k2 = _derivative(c, st, dtab, x1 + h * k1[0], x2 + h * k1[1], x3 + h * k1[2], x4 + h * k1[3],
                     x5 + h * k1[4], x6 + h * k1[5], x7 + h * k1[6], x8 + h * k1[7], u1, u2, m0, m1, m2, m3)
    k3 = _derivative(c, st, dtab, x1 + h * k2[0], x2 + h * k2[1], x3 + h * k2[2], x4 + h * k2[3],
                     x5 + h * k2[4], x6 + h * k2[5], x7 + h * k2[6], x8 + h * k2[7], u1, u2, m0, m1, m2, m3)
    k4 = _derivative(c, st, dtab, x1 + dt * k3[0], x2 + dt * k3[1], x3 + dt * k3[2], x4 + dt * k3[3],
                     x5 + dt * k3[4], x6 + dt * k3[5], x7 + dt * k3[6], x8 + dt * k3[7],
                     u1, u2, r1[0], r1[1], r1[2], r1[3])
    h6 = dt / 6.0
    return (_flush(x1 + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])),
            _flush(x2 + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])),
            _flush(x3 + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])),
            _flush(x4 + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])),
            _flush(x5 + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])),
            _flush(x6 + h6 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5])),
            _flush(x7 + h6 * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6])),
            _flush(x8 + h6 * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7])))


@kernel
def _outputs(c, st, dtab, x, u1, u2, r):
    x1, x2, x3, x4, x5, x6, x7, x8 = x
    f = _forces(c, st, dtab, x1, x2, x3, x4, x5, x6, x7, x8, r[0], r[1], r[2], r[3])
    d = _derivative(c, st, dtab, x1, x2, x3, x4, x5, x6, x7, x8, u1, u2, r[0], r[1], r[2], r[3])
    return (d[1], d[3], f[0], f[1], f[2], f[3], f[6], f[7], f[8], f[9], f[10], f[11], f[12], f[13], f[14],
            f[15])


# The same kernels for a plant without curves: the placeholder tables are the kernels' own constants.
_NT = PlantComponents().tables()[0] if BACKEND == 'numba' else PlantComponents().tables()[0].tolist()


@kernel
def _rk4_step_nt(c, x, u1, u2, r0, r1, dt):
    return _rk4_step(c, _NT, _NT, x, u1, u2, r0, r1, dt)


@kernel
def _outputs_nt(c, x, u1, u2, r):
    return _outputs(c, _NT, _NT, x, u1, u2, r)


@kernel
def _derivative_nt(c, x1, x2, x3, x4, x5, x6, x7, x8, u1, u2, r0, r1, r2, r3):
    return _derivative(c, _NT, _NT, x1, x2, x3, x4, x5, x6, x7, x8, u1, u2, r0, r1, r2, r3)
