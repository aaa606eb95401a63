"""Write the bag of an in-process run with the same topics and types as the ROS graph (road and ground
truth in blocks of the nodes' default sizes, the last block of each shorter)."""
from __future__ import annotations

import math
from types import SimpleNamespace

from halfcar_sim.messages import truth_row
from halfcar_sim.stepper import COMMAND_FRESH
from road_profile_publisher.config import build_road
from suspension_common import topic_names as tn
from suspension_common.blocks import ROAD_BLOCK, ROAD_COLUMNS, TRUTH_BLOCK, TRUTH_COLUMNS, BlockFiller, dtype_of
from suspension_common.timegrid import ns_to_stamp_fields, step_period_ns
from suspension_common.vehicle import STATE_NAMES

from .bagio import BagWriter, qos


class OfflineBag:
    """Observer for ``run_closed_loop``: one message per topic and step (a block every ROAD_BLOCK /
    TRUTH_BLOCK steps for road and truth), stamped with sim time."""

    TOPICS = (tn.ROAD, tn.STATE, tn.TRUTH, tn.COMMAND, tn.ESTIMATES)      # in the root namespace

    def __init__(self, path, scenario):
        self.bag = BagWriter(path)
        self.fq = {t: tn.full(t) for t in self.TOPICS}
        for t in self.TOPICS:
            self.bag.add_topic(self.fq[t], tn.TYPES[t], [qos(transient_local=t == tn.ROAD)])
        self.store = self.bag.store
        self.types = self.store.types
        self.every = scenario.estimates_every()
        self.speed = build_road(scenario.road_config()).speed
        self.law, self.regressor = scenario.law, scenario.regressor
        T = self.types
        self.Header = T['std_msgs/msg/Header']
        self.Time = T['builtin_interfaces/msg/Time']
        self.State = T['suspension_msgs/msg/HalfCarState']
        self.Truth = T['suspension_msgs/msg/PlantTruthBlock']
        self.Cmd = T['suspension_msgs/msg/ActuatorCommand']
        self.Est = T['suspension_msgs/msg/ParameterEstimates']
        self.Road = T['suspension_msgs/msg/RoadProfileBlock']
        dt_ns = step_period_ns(scenario.rate)
        self.blocks = {tn.ROAD: (BlockFiller(ROAD_COLUMNS, ROAD_BLOCK, dt_ns), self.Road),
                       tn.TRUTH: (BlockFiller(TRUTH_COLUMNS, TRUTH_BLOCK, dt_ns), self.Truth)}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for topic in self.blocks:
            self._write_block(topic)
        self.bag.close()

    def _add(self, topic, k, row):
        if self.blocks[topic][0].add(k, row):
            self._write_block(topic)

    def _write_block(self, topic):
        """The gathered rows of ``topic`` as one block message, stamped with its last sample's time."""
        import numpy as np
        filler, cls = self.blocks[topic]
        if not len(filler):
            return
        ns_last = (filler.first_step + len(filler) - 1) * filler.period_ns
        b = filler.fill(SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace())))
        extra = {'speed': self.speed} if topic == tn.ROAD else {}
        self.bag.write_msg(self.fq[topic], ns_last, cls(
            header=self._header(b.first_step * b.period_ns), first_step=b.first_step, period_ns=b.period_ns,
            count=b.count, **{c: np.asarray(getattr(b, c), dtype=dtype_of(c)) for c in filler.columns}, **extra))

    def _header(self, ns):
        sec, nanosec = ns_to_stamp_fields(ns)
        return self.Header(stamp=self.Time(sec=sec, nanosec=nanosec), frame_id='')

    def _state(self, k, ns, x, u_last, accel=None):
        a = accel if accel is not None else (0.0, 0.0)
        return self.State(header=self._header(ns), step=k, **dict(zip(STATE_NAMES, x)), u1_applied_last=u_last[0],
                          u2_applied_last=u_last[1], accel_valid=accel is not None, heave_accel=a[0],
                          pitch_accel=a[1])

    def observe(self, k, y, out, rec, r_k, ctrl):
        import numpy as np
        ns = rec.stamp_ns
        w = self.bag.write_msg
        t = ns * 1e-9
        self._add(tn.ROAD, k, (self.speed * t, *r_k))
        w(self.fq[tn.STATE], ns, self._state(k, ns, y, rec.measured_u_last or rec.u_last, rec.measured_accel))
        w(self.fq[tn.COMMAND], ns, self.Cmd(
            header=self._header(ns), step=k, u1=out.u1, u2=out.u2, u_y=out.u_y, u_phi=out.u_phi,
            s1=out.s1 if math.isfinite(out.s1) else 0.0, s2=out.s2 if math.isfinite(out.s2) else 0.0,
            saturated=bool(out.saturated), measurement_rejected=bool(out.rejected)))
        if k % self.every == 0:
            w(self.fq[tn.ESTIMATES], ns, self.Est(
                header=self._header(ns), law=self.law, regressor=self.regressor,
                theta1_hat=ctrl.heave.theta_hat, theta2_hat=ctrl.pitch.theta_hat, mass_hat=ctrl.mass_hat,
                inertia_hat=ctrl.inertia_hat, w1_hat=np.array(ctrl.heave.w_hat, dtype=np.float64),
                w2_hat=np.array(ctrl.pitch.w_hat, dtype=np.float64),
                p1_min_eigenvalue=ctrl.heave.min_eigenvalue_P(), p2_min_eigenvalue=ctrl.pitch.min_eigenvalue_P(),
                heave_excitation=ctrl.excitation[0], pitch_excitation=ctrl.excitation[1],
                heave_excited=bool(ctrl.excited[0]), pitch_excited=bool(ctrl.excited[1])))
        fresh = rec.source == COMMAND_FRESH
        flags = (bool(out.saturated) and fresh, bool(out.rejected) and fresh)
        self._add(tn.TRUTH, k, truth_row(rec, flags))
