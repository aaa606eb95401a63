"""Write the bag of an in-process run with the same topics and types as the ROS graph (road and ground
truth in blocks of the nodes' default sizes, the last block of each shorter)."""
from __future__ import annotations

from types import SimpleNamespace

from adaptive_suspension_controller.component import CommandOut, EstimatesOut
from halfcar_sim.component import StateOut, TruthOut
from road_profile_publisher.config import build_road
from suspension_common import topic_names as tn
from suspension_common.blocks import ROAD_BLOCK, ROAD_COLUMNS, TRUTH_BLOCK, TRUTH_COLUMNS, BlockFiller, dtype_of
from suspension_common.timegrid import ns_to_stamp_fields, step_period_ns
from suspension_common.vehicle import STATE_NAMES

from .bagio import BagWriter, qos


class OfflineBag:
    """Listener of ``run_closed_loop``: one message per record (a block every ROAD_BLOCK / TRUTH_BLOCK steps
    for road and truth), stamped with sim time."""

    TOPICS = (tn.ROAD, tn.STATE, tn.TRUTH, tn.COMMAND, tn.ESTIMATES)      # in the root namespace

    def __init__(self, path, scenario):
        self.bag = BagWriter(path)
        self.fq = {t: tn.full(t) for t in self.TOPICS}
        for t in self.TOPICS:
            self.bag.add_topic(self.fq[t], tn.TYPES[t], [qos(transient_local=t == tn.ROAD)])
        self.store = self.bag.store
        self.types = self.store.types
        self.speed = build_road(scenario.road_config()).speed
        T = self.types
        self.Header = T['std_msgs/msg/Header']
        self.Time = T['builtin_interfaces/msg/Time']
        self.State = T['suspension_msgs/msg/HalfCarState']
        self.Truth = T['suspension_msgs/msg/PlantTruthBlock']
        self.Cmd = T['suspension_msgs/msg/ActuatorCommand']
        self.Est = T['suspension_msgs/msg/ParameterEstimates']
        self.Road = T['suspension_msgs/msg/RoadProfileBlock']
        self.dt_ns = dt_ns = step_period_ns(scenario.rate)
        self.blocks = {tn.ROAD: (BlockFiller(ROAD_COLUMNS, ROAD_BLOCK, dt_ns), self.Road),
                       tn.TRUTH: (BlockFiller(TRUTH_COLUMNS, TRUTH_BLOCK, dt_ns), self.Truth)}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Write the last, partial blocks and close the bag."""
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

    def listen(self, rec):
        """One record of the in-process bus (``closedloop.run_closed_loop(listen=...)``), written as the
        recorder writes the message a node makes of it: the same rules (the command's flags and s1, s2 of a
        rejected state, the estimates' cadence, the truth's flags) because the same components made them."""
        kind = type(rec)
        w = self.bag.write_msg
        if kind is TruthOut:
            self._add(tn.TRUTH, rec.step, rec.row)
        elif kind is StateOut:
            ns = rec.step * self.dt_ns
            w(self.fq[tn.STATE], ns, self._state(rec.step, ns, rec.x, rec.forces, rec.accel))
        elif kind is CommandOut:
            w(self.fq[tn.COMMAND], rec.stamp_ns, self.Cmd(header=self._header(rec.stamp_ns),
                                                          **{f: getattr(rec, f) for f in CommandOut._fields[2:]},
                                                          step=rec.step))
        elif kind is EstimatesOut:
            import numpy as np
            fields = {f: (np.array(v, dtype=np.float64) if isinstance(v, tuple) else v)
                      for f, v in zip(EstimatesOut._fields[1:], rec[1:])}
            w(self.fq[tn.ESTIMATES], rec.stamp_ns, self.Est(header=self._header(rec.stamp_ns), **fields))
        elif kind is tuple and rec[0] == 'road':
            self._add(tn.ROAD, rec[1], rec[2])
