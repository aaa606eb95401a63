"""Filling the plant's messages in place (the node reuses one message per topic), and its status figures."""
import math

from suspension_common.status import StatusSchema

from .sources import COMMAND_FRESH
from .supervisor import COUNTERS


def fill_state(msg, k, stamp_fields, x, u_last=(0.0, 0.0), accel=None):
    """Fill a HalfCarState in place; ``stamp_fields`` = (sec, nanosec) of t_k."""
    st = msg.header.stamp
    st.sec, st.nanosec = stamp_fields
    msg.step = k
    (msg.y_c, msg.y_c_dot, msg.phi, msg.phi_dot, msg.y_1, msg.y_1_dot, msg.y_2, msg.y_2_dot) = x
    msg.u1_applied_last, msg.u2_applied_last = u_last
    msg.accel_valid = accel is not None
    msg.heave_accel, msg.pitch_accel = accel if accel is not None else (0.0, 0.0)
    return msg


class LatencyLog:
    """Latencies [s] kept as a histogram of constant memory, whatever the run's length: bins 0.5 % wide in log
    scale from 1 us to 100 s (quantiles to within 0.25 %; under 1 us counts in the first bin), the max exact.
    A half-hour real-time run adds 1.8 million latencies: as a list of floats, about 60 MB."""

    PER_DECADE = 460          # bins per factor 10: 10 ** (1 / 460) = 1.005
    LOW = 1e-6                # [s]
    DECADES = 8

    def __init__(self):
        self.counts = [0] * (self.PER_DECADE * self.DECADES + 1)
        self.n = 0
        self.max = 0.0

    def append(self, x: float):
        self.n += 1
        if x > self.max:
            self.max = x
        i = int(math.log10(x / self.LOW) * self.PER_DECADE) if x > self.LOW else 0
        self.counts[min(max(i, 0), len(self.counts) - 1)] += 1

    def __len__(self) -> int:
        return self.n

    def quantile(self, q: float) -> float:
        """The q-quantile [s]: the geometric middle of the bin that holds it."""
        rank, seen = q * (self.n - 1), 0
        for i, c in enumerate(self.counts):
            seen += c
            if seen > rank:
                return min(self.max, self.LOW * 10 ** ((i + 0.5) / self.PER_DECADE))
        return self.max


def latency_stats(latencies) -> dict:
    """Real time: median, p99 and max of the command latencies [us] ({} when there are none); ``latencies``: a
    LatencyLog or a sequence [s]."""
    if not latencies:
        return {}
    if isinstance(latencies, LatencyLog):
        q = latencies.quantile
        return {'latency_median_us': round(q(0.5) * 1e6, 1), 'latency_p99_us': round(q(0.99) * 1e6, 1),
                'latency_max_us': round(latencies.max * 1e6, 1)}
    import numpy as np
    lat = np.asarray(latencies) * 1e6
    return {'latency_median_us': round(float(np.median(lat)), 1),
            'latency_p99_us': round(float(np.percentile(lat, 99)), 1), 'latency_max_us': round(float(lat.max()), 1)}


HELD_SHARE = 0.995   # the share of commands on time below which the machine is said not to hold the rate
CHECK_AFTER = 1.0    # [s] of stepping before that is said (once), and again at the end in the summary


def rate_verdict(on_time: int, steps: int, p99_us: float | None, rate: float) -> str | None:
    """None when ``on_time`` of ``steps`` commands came before their next step (HELD_SHARE); otherwise the one
    line an operator needs: what the rate needs, what this machine gave (with the command latency's p99 [us]
    when known), and what to do."""
    if steps <= 0 or on_time >= HELD_SHARE * steps:
        return None
    p99 = f', command latency p99 {p99_us:.0f} us' if p99_us is not None else ''
    return (f'this machine does not hold {rate:g} Hz: {100 * on_time / steps:.1f} % of {steps} commands came before '
            f'the next step (needed: {100 * HELD_SHARE:g} % within {1e6 / rate:.0f} us){p99}; run at a lower --rate '
            f'(e.g. {rate / 2:g} Hz), or in lockstep (no --realtime), or see docs/realtime.md on placement')


def truth_row(rec, flags=(False, False), road_held=False) -> tuple:
    """One step's ground truth (a stepper.StepRecord) as a PlantTruthBlock row, in the order of
    suspension_common.blocks.TRUTH_COLUMNS; ``flags``: (saturated, measurement_rejected) of the fresh
    command applied, ``road_held``: road sample k+1 was missing and the last one was held."""
    p, o = rec.params, rec.outputs
    return (*rec.state, *rec.u_last, *o[:8], *rec.static_loads, p.M, p.I, rec.road[0], rec.road[2], rec.u1,
            rec.u2, *o[8:14], rec.source, rec.source == COMMAND_FRESH, bool(rec.limited), bool(road_held),
            bool(flags[0]), bool(flags[1]), o[14] > 0.5, o[15] > 0.5)


# The plant's status on /diagnostics ('halfcar_sim: plant'), one type per key: the runner, the stack
# watcher and the analysis of a bag read these fields (suspension_common.status).
PLANT_STATUS = StatusSchema(': plant', {
    'step': int, **{name: int for name in COUNTERS}, 'controller_back_at_step': int, 'truth_block': int,
    'controller_is_lost': bool, 'road_is_held': bool, 'intruders_refused': bool,
    'stepping_wall_s': float, 'latency_median_us': float, 'latency_p99_us': float, 'latency_max_us': float,
    'refused_publishers': str, 'scheduling': str, 'memory_locked': bool},
    {'refused_untrusted ': int, 'intruders ': str})
