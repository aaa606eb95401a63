"""The simulation time grid: step k is at t_k = k * dt_ns nanoseconds (pure, no ROS)."""
import math


def step_period_ns(rate_hz: float) -> int:
    """The step period [ns] of a rate [Hz]; the rate must give a whole number of ns."""
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)) or \
            not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f'rate must be a number > 0 Hz, got {rate_hz!r}')
    dt_ns = round(1e9 / rate_hz)
    if dt_ns <= 0 or abs(dt_ns - 1e9 / rate_hz) > 1e-6 * dt_ns:
        raise ValueError(f'rate {rate_hz} Hz does not give a whole number of nanoseconds per step')
    return int(dt_ns)


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time (or anything with sec, nanosec) to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp_fields(ns: int) -> tuple[int, int]:
    return divmod(int(ns), 1_000_000_000)
