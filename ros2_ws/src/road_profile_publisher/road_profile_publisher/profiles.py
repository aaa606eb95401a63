"""Road profiles as functions of distance, and the two-wheel road input at a speed.

Pure Python/numpy, no ROS. A profile gives the elevation z(s) [m] and its slope dz/ds [1]
at distances s [m] (arrays in, arrays out); the road is flat (z = 0) for s < 0. The
vertical road velocity a wheel sees at speed V is dz/dt = V * dz/ds. The rear wheel meets
the same road (a + b) later in distance, i.e. (a + b) / V later in time.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from suspension_common.vehicle import TABLE2

ISO8608_CLASSES = 'ABCDEFGH'
ISO8608_N0 = 0.1  # [cycles/m] reference spatial frequency


class Profile:
    """Base class: ``evaluate(s) -> (z, dz/ds)`` for an array of distances s [m]."""

    def evaluate(self, s):
        raise NotImplementedError

    def __add__(self, other: 'Profile') -> 'Profile':
        return SumProfile(self, other)


class SumProfile(Profile):
    """Superposition of profiles (e.g. a bump followed by a random road)."""

    def __init__(self, *parts: Profile):
        self.parts = parts

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        z = np.zeros_like(s)
        dz = np.zeros_like(s)
        for part in self.parts:
            zi, dzi = part.evaluate(s)
            z += zi
            dz += dzi
        return z, dz


def _positive(name, value):
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return value


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


class Bump(Profile):
    """(1 - cos) bump: z = h/2 * (1 - cos(2*pi*(s - s0)/l_b)) for s0 <= s <= s0 + l_b."""

    def __init__(self, height: float = 0.035, length: float = 0.40, position: float = 5.0):
        self.height = _finite('bump height', height)
        self.length = _positive('bump length', length)
        self.position = _finite('bump position', position)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        xi = (s - self.position) / self.length
        inside = (xi >= 0.0) & (xi <= 1.0)
        w = 2.0 * math.pi * xi
        z = np.where(inside, 0.5 * self.height * (1.0 - np.cos(w)), 0.0)
        dz = np.where(inside, 0.5 * self.height * 2.0 * math.pi / self.length * np.sin(w), 0.0)
        return z, dz

    @property
    def end(self) -> float:
        return self.position + self.length


class SineSweep(Profile):
    """Bounce sine sweep: z = A*w(s)*sin(2*pi*psi(s)) on [start, start + span].

    The spatial frequency n(s) = dpsi/ds goes linearly from n_start to n_end [cycles/m]
    (at speed V the temporal frequency is n*V [Hz]). w(s) is a raised-cosine taper of
    ``taper`` metres at both ends so that the profile and its slope stay continuous.
    """

    def __init__(self, amplitude: float = 0.01, n_start: float = 0.045, n_end: float = 0.45,
                 start: float = 2.0, span: float = 100.0, taper: float = 1.0):
        self.amplitude = _finite('sweep amplitude', amplitude)
        self.n_start = _positive('sweep n_start', n_start)
        self.n_end = _positive('sweep n_end', n_end)
        self.start = _finite('sweep start', start)
        self.span = _positive('sweep span', span)
        self.taper = float(taper)
        if not (0.0 <= self.taper <= 0.5 * self.span):
            raise ValueError(f'sweep taper must lie in [0, span/2], got {taper!r}')

    @classmethod
    def from_frequencies(cls, amplitude: float, f_start: float, f_end: float, speed: float,
                         start: float, span: float, taper: float = 1.0) -> 'SineSweep':
        """A sweep between two temporal frequencies [Hz] at a vehicle speed [m/s]."""
        speed = _positive('speed', speed)
        return cls(amplitude, _positive('f_start', f_start) / speed,
                   _positive('f_end', f_end) / speed, start, span, taper)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        d = s - self.start
        inside = (d >= 0.0) & (d <= self.span)
        dc = np.clip(d, 0.0, self.span)
        rate = (self.n_end - self.n_start) / self.span
        psi = self.n_start * dc + 0.5 * rate * dc * dc
        n = self.n_start + rate * dc
        sin = np.sin(2.0 * math.pi * psi)
        cos = np.cos(2.0 * math.pi * psi)
        w = np.ones_like(s)
        dw = np.zeros_like(s)
        if self.taper > 0.0:
            for edge, sign in ((dc, 1.0), (self.span - dc, -1.0)):
                ramp = edge < self.taper
                arg = math.pi * edge / self.taper
                w = np.where(ramp, w * 0.5 * (1.0 - np.cos(arg)), w)
                dw = np.where(ramp, sign * 0.5 * math.pi / self.taper * np.sin(arg), dw)
        z = np.where(inside, self.amplitude * w * sin, 0.0)
        dz = np.where(inside, self.amplitude * (dw * sin + w * 2.0 * math.pi * n * cos), 0.0)
        return z, dz


def iso8608_psd(n, road_class: str, waviness: float = 2.0):
    """ISO 8608 displacement PSD G_d(n) [m^3] (one-sided, per cycles/m) of a road class A-H."""
    k = iso8608_class_index(road_class)
    g0 = 16e-6 * 4.0 ** k
    return g0 * (np.asarray(n, dtype=float) / ISO8608_N0) ** (-waviness)


def iso8608_class_index(road_class: str) -> int:
    if not isinstance(road_class, str) or road_class.upper() not in ISO8608_CLASSES or len(road_class) != 1:
        raise ValueError(f'ISO 8608 road class must be one of {list(ISO8608_CLASSES)}, got {road_class!r}')
    return ISO8608_CLASSES.index(road_class.upper())


class Iso8608(Profile):
    """Random road of an ISO 8608 class by harmonic superposition, reproducible from a seed.

    z(s) = sum_i A_i cos(2*pi*n_i*(s - start) + phi_i): one component in each band
    [n_min + i*dn, n_min + (i+1)*dn) up to n_max, at a frequency n_i drawn uniformly inside
    its band (so the profile does not repeat every 1/dn metres), A_i = sqrt(2 G_d(n_i) dn)
    and phases phi_i uniform; both drawn from the seed.
    The profile is generated in distance, so front and rear wheels see the same road.
    ``start`` is where it begins; a raised-cosine fade-in of ``fade`` metres keeps the
    elevation continuous there.
    """

    def __init__(self, road_class: str = 'B', seed: int = 0, n_min: float = 0.01,
                 n_max: float = 10.0, dn: float = 0.01, waviness: float = 2.0,
                 start: float = 0.0, fade: float = 2.0):
        self.road_class = road_class.upper() if isinstance(road_class, str) else road_class
        iso8608_class_index(road_class)
        self.n_min = _positive('iso8608 n_min', n_min)
        self.n_max = _positive('iso8608 n_max', n_max)
        self.dn = _positive('iso8608 dn', dn)
        if self.n_max <= self.n_min:
            raise ValueError(f'iso8608 n_max ({n_max}) must exceed n_min ({n_min})')
        self.waviness = _positive('iso8608 waviness', waviness)
        self.start = _finite('iso8608 start', start)
        self.fade = float(fade)
        if not (math.isfinite(self.fade) and self.fade >= 0.0):
            raise ValueError(f'iso8608 fade must be >= 0, got {fade!r}')
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ValueError(f'iso8608 seed must be an integer, got {seed!r}')
        self.seed = int(seed)
        bands = int(round((self.n_max - self.n_min) / self.dn))
        rng = np.random.default_rng(self.seed)
        self.n = self.n_min + (np.arange(bands) + rng.uniform(0.0, 1.0, bands)) * self.dn
        self.amplitudes = np.sqrt(2.0 * iso8608_psd(self.n, self.road_class, self.waviness) * self.dn)
        self.phases = rng.uniform(0.0, 2.0 * math.pi, bands)
        self._k = 2.0 * math.pi * self.n

    def harmonics(self, d, block: int = 4096):
        """sum_i A_i cos(k_i d + phi_i) and its derivative in d, directly (any distances d [m])."""
        z = np.zeros_like(d)
        dz = np.zeros_like(d)
        for i in range(0, d.size, block):
            arg = np.outer(d[i:i + block], self._k) + self.phases
            z[i:i + block] = np.cos(arg) @ self.amplitudes
            dz[i:i + block] = -(np.sin(arg) @ (self.amplitudes * self._k))
        return z, dz

    def harmonics_uniform(self, d, chunk: int = 32):
        """The same sums for equally spaced d, with a cos and sin per harmonic only for the
        first ``chunk`` samples: sample c + r is exp(i(k d_r + phi)) * exp(i k (d_c - d_0)),
        one complex product. For the road on the simulation grid: some 30 times fewer
        transcendental calls (a 1000-step block of both wheels 8.5 ms instead of 71 ms),
        equal to ``harmonics`` within the rounding of its large arguments (1e-13 of the
        elevation's RMS near the start, 1e-10 at 10 km; tested)."""
        base = np.exp(1j * (np.outer(d[:chunk], self._k) + self.phases))
        ak = self.amplitudes * self._k
        z = np.empty_like(d)
        dz = np.empty_like(d)
        for c in range(0, d.size, chunk):
            e = base[:min(chunk, d.size - c)] * np.exp(1j * self._k * (d[c] - d[0]))
            z[c:c + chunk] = e.real @ self.amplitudes
            dz[c:c + chunk] = -(e.imag @ ak)
        return z, dz

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        flat = s.reshape(-1)
        d = flat - self.start
        steps = np.diff(d)
        if d.size >= 64 and np.all(np.abs(steps - steps[0]) <= 1e-9 * abs(steps[0])) and steps[0] != 0.0:
            z, dz = self.harmonics_uniform(d)
        else:
            z, dz = self.harmonics(d)
        w = np.where(d >= 0.0, 1.0, 0.0)
        dw = np.zeros_like(flat)
        if self.fade > 0.0:
            ramp = (d >= 0.0) & (d < self.fade)
            arg = math.pi * d / self.fade
            w = np.where(ramp, 0.5 * (1.0 - np.cos(arg)), w)
            dw = np.where(ramp, 0.5 * math.pi / self.fade * np.sin(arg), dw)
        # Subtract the value at the start so the road begins at zero elevation.
        z0 = float(np.cos(self.phases) @ self.amplitudes)
        zz = w * (z - z0)
        dzz = w * dz + dw * (z - z0)
        return zz.reshape(s.shape), dzz.reshape(s.shape)


class Tabulated(Profile):
    """Elevation given at increasing distances, linearly interpolated (slope per segment).

    Outside the table the road holds the first/last elevation (flat, zero slope).
    """

    def __init__(self, distance, elevation, source: str = 'table'):
        self.distance = np.asarray(distance, dtype=float)
        self.elevation = np.asarray(elevation, dtype=float)
        self.source = source
        if self.distance.ndim != 1 or self.distance.size < 2 or self.distance.shape != self.elevation.shape:
            raise ValueError(f'{source}: needs at least two (distance, elevation) rows')
        if not np.all(np.diff(self.distance) > 0.0):
            raise ValueError(f'{source}: distances must increase strictly')
        self._slope = np.diff(self.elevation) / np.diff(self.distance)

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        z = np.interp(s, self.distance, self.elevation)
        idx = np.searchsorted(self.distance, s, side='right') - 1
        inside = (idx >= 0) & (idx < self._slope.size)
        dz = np.where(inside, self._slope[np.clip(idx, 0, self._slope.size - 1)], 0.0)
        return z, dz


def load_csv(path: str | Path, speed: float | None = None) -> Tabulated:
    """Read a road file: a header ``distance,elevation`` [m, m] or ``time,elevation`` [s, m].

    A ``time`` column is turned into distance with ``speed`` [m/s]. Blank lines and lines
    starting with ``#`` are skipped. A malformed file raises ValueError naming the line.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f'{path}: road file not found')
    rows = []
    header = None
    with path.open(newline='') as fh:
        for lineno, row in enumerate(csv.reader(fh), start=1):
            if not row or not ''.join(row).strip() or row[0].lstrip().startswith('#'):
                continue
            cells = [c.strip() for c in row]
            if header is None:
                header = [c.lower() for c in cells]
                if header not in (['distance', 'elevation'], ['time', 'elevation']):
                    raise ValueError(f'{path}:{lineno}: header must be "distance,elevation" or '
                                     f'"time,elevation", got {",".join(cells)!r}')
                continue
            if len(cells) != 2:
                raise ValueError(f'{path}:{lineno}: expected 2 columns, got {len(cells)}')
            try:
                a, z = float(cells[0]), float(cells[1])
            except ValueError:
                raise ValueError(f'{path}:{lineno}: not a number in {",".join(cells)!r}') from None
            if not (math.isfinite(a) and math.isfinite(z)):
                raise ValueError(f'{path}:{lineno}: non-finite value in {",".join(cells)!r}')
            if rows and a <= rows[-1][0]:
                raise ValueError(f'{path}:{lineno}: {header[0]} {a} does not increase '
                                 f'(previous {rows[-1][0]})')
            rows.append((a, z))
    if header is None:
        raise ValueError(f'{path}: empty road file')
    if len(rows) < 2:
        raise ValueError(f'{path}: needs at least two data rows, found {len(rows)}')
    col = np.array(rows)
    dist = col[:, 0]
    if header[0] == 'time':
        if speed is None:
            raise ValueError(f'{path}: a time column needs the vehicle speed')
        dist = dist * _positive('speed', speed)
    return Tabulated(dist, col[:, 1], source=str(path))


class RoadInput:
    """The two-wheel road input of a vehicle at constant speed over a profile.

    The front tyre is at distance s = speed * t (plus ``start_distance``); the rear tyre at
    s - wheelbase, so it sees the front input delayed by wheelbase / speed.
    """

    def __init__(self, profile: Profile, speed: float = 40.0 / 3.6, wheelbase: float = TABLE2.wheelbase,
                 start_distance: float = 0.0):
        self.profile = profile
        self.speed = _positive('speed', speed)
        self.wheelbase = _positive('wheelbase', wheelbase)
        self.start_distance = _finite('start_distance', start_distance)

    def at_times(self, t):
        """Arrays (distance, yo1, yo1_dot, yo2, yo2_dot) at times t [s]."""
        t = np.asarray(t, dtype=float)
        s = self.start_distance + self.speed * t
        zf, dzf = self.profile.evaluate(s)
        zr, dzr = self.profile.evaluate(s - self.wheelbase)
        return s, zf, self.speed * dzf, zr, self.speed * dzr
