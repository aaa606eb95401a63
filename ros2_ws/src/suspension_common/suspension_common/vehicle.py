"""The half car of the paper in one place (pure, no ROS): Table 2, the state's names and
indices, the static loads of eq. (6) and the suspension deflections of eq. (7).

Every package takes the vehicle from here: the plant (``halfcar_sim.plant.HalfCarParams`` is
``VehicleParams``), the controller's known geometry, the baselines' nominal model and the road's
wheelbase (the rear wheel follows the front one by (a + b)/V).

States x = [y_c, y_c_dot, phi, phi_dot, y_1, y_1_dot, y_2, y_2_dot] (x1 ... x8 of the paper, eq. (3)),
deviations from static equilibrium, SI units; ``Y_C`` ... ``Y_2_DOT`` are their indices.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

STATE_NAMES = ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot')
STATE_UNITS = ('m', 'm/s', 'rad', 'rad/s', 'm', 'm/s', 'm', 'm/s')
# Indices into a state vector (plain ints: they index tuples, lists and numpy columns alike).
Y_C, Y_C_DOT, PHI, PHI_DOT, Y_1, Y_1_DOT, Y_2, Y_2_DOT = range(8)


@dataclass(frozen=True)
class VehicleParams:
    """Half-car parameters; the defaults are Table 2 of the paper (SI units)."""

    M: float = 1590.0       # [kg] sprung (body) mass
    I: float = 750.0        # [kg m^2] body pitch inertia
    m_f: float = 120.0      # [kg] front unsprung mass
    m_r: float = 150.0      # [kg] rear unsprung mass
    k_f1: float = 15000.0   # [N/m] front spring, linear part
    k_r1: float = 15000.0   # [N/m] rear spring, linear part
    k_nf1: float = 1000.0   # [N/m^3] front spring, cubic part
    k_nr1: float = 1000.0   # [N/m^3] rear spring, cubic part
    k_f2: float = 200000.0  # [N/m] front tyre stiffness
    k_r2: float = 140000.0  # [N/m] rear tyre stiffness
    b_f2: float = 1500.0    # [N s/m] front tyre damping
    b_r2: float = 2000.0    # [N s/m] rear tyre damping
    b_e: float = 1500.0     # [N s/m] suspension damper in extension (dy_dot > 0)
    b_c: float = 1200.0     # [N s/m] suspension damper in compression (dy_dot < 0)
    a: float = 1.18         # [m] centre of mass to front axle
    b: float = 1.77         # [m] centre of mass to rear axle
    g: float = 9.81         # [m/s^2] gravity (static loads only)

    _POSITIVE = ('M', 'I', 'm_f', 'm_r', 'k_f1', 'k_r1', 'k_f2', 'k_r2', 'b_f2', 'b_r2',
                 'b_e', 'b_c', 'a', 'b', 'g')
    _NON_NEGATIVE = ('k_nf1', 'k_nr1')
    UNITS = {'M': 'kg', 'I': 'kg m^2', 'm_f': 'kg', 'm_r': 'kg', 'k_f1': 'N/m', 'k_r1': 'N/m',
             'k_nf1': 'N/m^3', 'k_nr1': 'N/m^3', 'k_f2': 'N/m', 'k_r2': 'N/m', 'b_f2': 'N s/m',
             'b_r2': 'N s/m', 'b_e': 'N s/m', 'b_c': 'N s/m', 'a': 'm', 'b': 'm', 'g': 'm/s^2'}
    DESCRIPTIONS = {'M': 'sprung (body) mass', 'I': 'body pitch inertia', 'm_f': 'front unsprung mass',
                    'm_r': 'rear unsprung mass', 'k_f1': 'front spring, linear part',
                    'k_r1': 'rear spring, linear part', 'k_nf1': 'front spring, cubic part',
                    'k_nr1': 'rear spring, cubic part', 'k_f2': 'front tyre stiffness', 'k_r2': 'rear tyre stiffness',
                    'b_f2': 'front tyre damping', 'b_r2': 'rear tyre damping',
                    'b_e': 'suspension damper in extension (deflection rate > 0)',
                    'b_c': 'suspension damper in compression (deflection rate < 0)',
                    'a': 'centre of mass to front axle', 'b': 'centre of mass to rear axle',
                    'g': 'gravity (static loads only)'}

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'HalfCarParams.{f.name} must be a number, got {value!r}')
            if not math.isfinite(value):
                raise ValueError(f'HalfCarParams.{f.name} must be finite, got {value!r}')
            if f.name in self._POSITIVE and not value > 0.0:
                raise ValueError(f'HalfCarParams.{f.name} must be > 0, got {value!r}')
            if f.name in self._NON_NEGATIVE and value < 0.0:
                raise ValueError(f'HalfCarParams.{f.name} must be >= 0, got {value!r}')

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def with_overrides(self, **overrides: float) -> 'VehicleParams':
        """A copy with some fields replaced; an unknown field name is a ValueError."""
        unknown = sorted(set(overrides) - set(self.field_names()))
        if unknown:
            raise ValueError(f'unknown HalfCarParams field(s) {unknown}; valid: {list(self.field_names())}')
        return dataclasses.replace(self, **{k: float(v) for k, v in overrides.items()})

    @property
    def wheelbase(self) -> float:
        """a + b [m]: the rear wheel meets the road the front one met (a + b)/V earlier."""
        return self.a + self.b

    def static_loads(self) -> tuple[float, float]:
        """Static tyre loads (F_f, F_r) [N], eq. (6)."""
        ab = self.wheelbase
        front = (self.M * self.g * self.b + self.m_f * self.g * ab) / ab
        rear = (self.M * self.g * self.a + self.m_r * self.g * ab) / ab
        return front, rear


TABLE2 = VehicleParams()


def deflections(x, a: float, b: float, sin=math.sin, cos=math.cos) -> tuple:
    """Suspension deflections eq. (7) and their rates (dy_f, dy_r, dy_f_dot, dy_r_dot) [m, m/s]:
    dy_f = y_c + a sin(phi) - y_1, dy_r = y_c - b sin(phi) - y_2.

    ``x`` is one state (eight floats), or eight columns (``states.T`` with ``np.sin``, ``np.cos``
    as ``sin``, ``cos``). The plant's compiled kernel computes the same expressions inline (a test
    holds its outputs to this function).
    """
    s, c = sin(x[PHI]), cos(x[PHI])
    w = x[PHI_DOT]
    return (x[Y_C] + a * s - x[Y_1], x[Y_C] - b * s - x[Y_2],
            x[Y_C_DOT] + a * w * c - x[Y_1_DOT], x[Y_C_DOT] - b * w * c - x[Y_2_DOT])


@dataclass(frozen=True)
class Geometry:
    """The axle positions each part of a run uses: the plant's (the truth), the controller's known
    a, b and the road's wheelbase. By default all follow the plant; a scenario may set the controller's
    or the road's on purpose (a mismatch study), and ``mismatch`` says so."""

    plant_a: float
    plant_b: float
    controller_a: float
    controller_b: float
    road_wheelbase: float

    def mismatch(self, tol: float = 1e-12) -> list[str]:
        """What differs from the plant, one sentence each ([] when everything follows it)."""
        out = []
        if abs(self.controller_a - self.plant_a) > tol or abs(self.controller_b - self.plant_b) > tol:
            out.append(f'controller a, b = {self.controller_a:g}, {self.controller_b:g} m, '
                       f'plant {self.plant_a:g}, {self.plant_b:g} m')
        wb = self.plant_a + self.plant_b
        if abs(self.road_wheelbase - wb) > tol:
            out.append(f'road wheelbase {self.road_wheelbase:g} m, plant a + b = {wb:g} m')
        return out
