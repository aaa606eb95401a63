"""The plant's real components beyond the paper's formulas (pure, no ROS): one-sided tyres, measured
spring and damper curves, bump stops. The actuator's dynamics are in ``halfcar_sim.actuator``.

Sign conventions (the plant's, eq. (7)): a deflection dy = y_body_at_axle - y_wheel is positive in
extension (rebound), and a suspension force is positive when it pulls body and wheel together (it acts
on the body as -F, on the wheel as +F), so a spring or a damper curve rises through (0, 0). Damper
dynamometer sheets usually print rebound forces positive against positive (rebound) velocities and
compression forces as positive numbers against compression velocities: give the compression half with
both signs negative.

    tyre_contact   'linear' (the paper's two-sided spring, the default) or 'one_sided': the total tyre
                   force N = F_static - Z (static load minus the dynamic load Z = k2 (y_w - y_o) +
                   b2 (y_w' - y_o')) is never negative; the wheel leaves the road when N would be < 0
                   and flies (Z held at F_static) until N > 0 again.
    spring_curve   force [N] against deflection from static equilibrium [m], per axle: replaces
                   k1 dy + kn dy^3.
    damper_curve   force [N] against deflection rate [m/s], per axle: replaces b_e / b_c.
    bump_stop      beyond |dy| > clearance, in rebound and compression alike, an elastic force
                   F = sign(dy) stiffness (|dy| - clearance)^exponent [N] (stiffness in N/m^exponent)
                   added to the spring's; no damping of its own.

A curve is interpolated by the monotone piecewise cubic of Fritsch and Carlson (PCHIP, the slopes
``pchip_slopes`` gives; continuous in value and slope, no overshoot between points) and extended past
its ends by straight lines with the end slopes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .fmu_as_plant import FmuPlantSpec

TYRE_CONTACTS = ('linear', 'one_sided')
# The component keys of a scenario's ``plant:`` and of the node's ``plant.*`` parameters: the tyre model by
# name, the others as mappings (YAML text in a node parameter); the axis each curve is given against.
MAPPED = ('spring_curve', 'damper_curve', 'bump_stop')
KEYS = {'tyre_contact': str, **{k: dict for k in MAPPED},
        'fmu': str, 'inputs': dict, 'outputs': dict, 'fmu_parameters': dict}   # an FMU as the plant (fmu_as_plant)
CURVE_AXES = {'spring_curve': 'deflection', 'damper_curve': 'velocity'}


def pchip_slopes(x, y) -> list[float]:
    """The knot slopes of the monotone piecewise cubic Hermite interpolant (Fritsch-Carlson, with the
    three-point end slopes made shape-preserving: the choice of scipy's PchipInterpolator)."""
    n = len(x)
    h = [x[i + 1] - x[i] for i in range(n - 1)]
    m = [(y[i + 1] - y[i]) / h[i] for i in range(n - 1)]
    if n == 2:
        return [m[0], m[0]]
    d = [0.0] * n
    for k in range(1, n - 1):
        if m[k - 1] * m[k] <= 0.0:
            d[k] = 0.0
        else:
            w1, w2 = 2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / m[k - 1] + w2 / m[k])
    d[0] = _edge(h[0], h[1], m[0], m[1])
    d[-1] = _edge(h[-1], h[-2], m[-1], m[-2])
    return d


def _edge(h0, h1, m0, m1) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if math.copysign(1.0, d) != math.copysign(1.0, m0):
        return 0.0
    if math.copysign(1.0, m0) != math.copysign(1.0, m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return d


@dataclass(frozen=True)
class Curve:
    """A force curve per axle: ``x`` the deflection [m] or deflection rate [m/s] (strictly increasing,
    through 0), ``front`` and ``rear`` the forces [N] there (strictly increasing, 0 at x = 0)."""

    x: tuple
    front: tuple
    rear: tuple

    @classmethod
    def parse(cls, data, key: str, axis: str) -> 'Curve':
        """From a scenario mapping {axis: [...], front: [...], rear: [...]}; a bad curve is a ValueError
        naming ``key`` (e.g. 'plant.damper_curve') and what is wrong."""
        if isinstance(data, Curve):
            return data
        if not isinstance(data, dict) or set(data) != {axis, 'front', 'rear'}:
            got = sorted(data) if isinstance(data, dict) else type(data).__name__
            raise ValueError(f'{key} must be a mapping with the lists {axis}, front, rear; got {got}')
        cols = {}
        for name in (axis, 'front', 'rear'):
            v = data[name]
            if not isinstance(v, (list, tuple)) or not all(isinstance(e, (int, float)) and not isinstance(e, bool)
                                                           for e in v):
                raise ValueError(f'{key}.{name} must be a list of numbers, got {v!r}')
            if not all(math.isfinite(e) for e in v):
                raise ValueError(f'{key}.{name} must be finite, got {v!r}')
            cols[name] = tuple(float(e) for e in v)
        x = cols[axis]
        if len(x) < 3:
            raise ValueError(f'{key}.{axis} needs at least 3 points (one below 0, 0, one above), got {len(x)}')
        for name in ('front', 'rear'):
            if len(cols[name]) != len(x):
                raise ValueError(f'{key}.{name} has {len(cols[name])} values, {key}.{axis} {len(x)}: '
                                 'they must be of equal length')
        if any(b <= a for a, b in zip(x, x[1:])):
            raise ValueError(f'{key}.{axis} must be strictly increasing (sorted, no repeats), got {list(x)}')
        if 0.0 not in x or x[0] >= 0.0 or x[-1] <= 0.0:
            raise ValueError(f'{key}.{axis} must hold 0 (static equilibrium, at rest) between a negative and '
                             f'a positive point, got {list(x)}')
        i0 = x.index(0.0)
        for name in ('front', 'rear'):
            y = cols[name]
            if y[i0] != 0.0:
                raise ValueError(f'{key}.{name} must be 0 N at {axis} = 0 (the curve is the force beyond the '
                                 f'static one), got {y[i0]!r}')
            if any(b <= a for a, b in zip(y, y[1:])):
                raise ValueError(f'{key}.{name} must be strictly increasing with {axis} (a force that resists '
                                 f'the motion), got {list(y)}')
        return cls(x, cols['front'], cols['rear'])

    def table(self) -> np.ndarray:
        """The kernel's form: rows x, front values, front slopes, rear values, rear slopes."""
        return np.array([self.x, self.front, pchip_slopes(self.x, self.front),
                         self.rear, pchip_slopes(self.x, self.rear)], dtype=np.float64)

    def to_mapping(self, axis: str) -> dict:
        return {axis: list(self.x), 'front': list(self.front), 'rear': list(self.rear)}


@dataclass(frozen=True)
class BumpStop:
    """An elastic stop beyond +-clearance [m]: F = sign(dy) stiffness (|dy| - clearance)^exponent [N]."""

    clearance: float
    stiffness: float
    exponent: float = 1.0

    def __post_init__(self):
        for name, lo in (('clearance', 0.0), ('stiffness', 0.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > lo):
                raise ValueError(f'plant.bump_stop.{name} must be a finite number > 0, got {v!r}')
        e = self.exponent
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not (math.isfinite(e) and 1.0 <= e <= 5.0):
            raise ValueError(f'plant.bump_stop.exponent must be a number in [1, 5], got {e!r}')

    @classmethod
    def parse(cls, data) -> 'BumpStop':
        if isinstance(data, BumpStop):
            return data
        keys = {'clearance', 'stiffness', 'exponent'}
        if not isinstance(data, dict) or not {'clearance', 'stiffness'} <= set(data) <= keys:
            raise ValueError(f'plant.bump_stop must be a mapping {{clearance: m, stiffness: N/m^exponent, '
                             f'exponent: 1}}, got {data!r}')
        return cls(data['clearance'], data['stiffness'], data.get('exponent', 1.0))


_NO_TABLE = np.zeros((5, 3), dtype=np.float64)


@dataclass(frozen=True)
class PlantComponents:
    """The components a plant is made of; the defaults are the paper's model (``paper()``)."""

    tyre_contact: str = 'linear'
    spring_curve: Curve | None = None
    damper_curve: Curve | None = None
    bump_stop: BumpStop | None = None
    fmu: 'FmuPlantSpec | None' = None    # an FMU as the plant (halfcar_sim.fmu_as_plant); the rest then only
    #                                      computes the ground-truth outputs the FMU's mapping leaves out

    def __post_init__(self):
        if self.tyre_contact not in TYRE_CONTACTS:
            raise ValueError(f'plant.tyre_contact must be one of {", ".join(TYRE_CONTACTS)}, '
                             f'got {self.tyre_contact!r}')

    @classmethod
    def from_mapping(cls, data: dict) -> 'PlantComponents':
        """From the component keys (KEYS) of a scenario's ``plant:`` (the others are HalfCarParams fields)."""
        curves = {k: Curve.parse(data[k], f'plant.{k}', axis) if data.get(k) is not None else None
                  for k, axis in CURVE_AXES.items()}
        fmu = None
        if data.get('fmu') is not None:
            from .fmu_as_plant import FmuPlantSpec
            fmu = FmuPlantSpec.parse(data)
        return cls(data.get('tyre_contact', 'linear'), curves['spring_curve'], curves['damper_curve'],
                   BumpStop.parse(data['bump_stop']) if data.get('bump_stop') is not None else None, fmu)

    def without_fmu(self) -> 'PlantComponents':
        return PlantComponents(self.tyre_contact, self.spring_curve, self.damper_curve, self.bump_stop)

    def to_mapping(self) -> dict:
        """The scenario form (only what differs from the paper's model)."""
        out = {}
        if self.tyre_contact != 'linear':
            out['tyre_contact'] = self.tyre_contact
        for k, axis in CURVE_AXES.items():
            if getattr(self, k) is not None:
                out[k] = getattr(self, k).to_mapping(axis)
        if self.bump_stop is not None:
            b = self.bump_stop
            out['bump_stop'] = {'clearance': b.clearance, 'stiffness': b.stiffness, 'exponent': b.exponent}
        if self.fmu is not None:
            f = self.fmu
            out.update(fmu=f.path, inputs=dict(f.inputs), outputs=dict(f.outputs), fmu_parameters=dict(f.parameters))
        return out

    @property
    def is_paper(self) -> bool:
        return self == PlantComponents()

    def kernel_constants(self) -> tuple:
        """The kernel's switches and bump-stop constants (floats): one-sided tyre, spring curve, damper
        curve (1.0 / 0.0), bump clearance [m] (inf: none), stiffness, exponent."""
        b = self.bump_stop
        return (float(self.tyre_contact == 'one_sided'), float(self.spring_curve is not None),
                float(self.damper_curve is not None), b.clearance if b else math.inf, b.stiffness if b else 0.0,
                b.exponent if b else 1.0)

    def tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(spring table, damper table) for the kernel (a placeholder where the curve is not used)."""
        return (self.spring_curve.table() if self.spring_curve else _NO_TABLE,
                self.damper_curve.table() if self.damper_curve else _NO_TABLE)


PAPER = PlantComponents()
