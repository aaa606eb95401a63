"""Write the bag of an in-process run with the same topics and types as the ROS graph."""
from __future__ import annotations

import math

from halfcar_sim.stepper import COMMAND_FRESH
from road_profile_publisher.config import build_road
from suspension_common import topic_names as tn

from .bagio import BagWriter, qos


class OfflineBag:
    """Observer for ``run_closed_loop``: one message per topic and step, stamped with sim time."""

    TOPICS = (tn.ROAD, tn.STATE, tn.TRUTH, tn.COMMAND, tn.ESTIMATES)      # in the root namespace

    def __init__(self, path, scenario):
        self.bag = BagWriter(path)
        self.fq = {t: tn.full(t) for t in self.TOPICS}
        for t in self.TOPICS:
            self.bag.add_topic(self.fq[t], tn.TYPES[t], [qos(transient_local=t == tn.ROAD)])
        self.store = self.bag.store
        self.types = self.store.types
        self.every = scenario.estimates_every()
        self.params = None      # the plant's parameters of the last step written, and their static loads
        self.speed = build_road(scenario.road_config()).speed
        self.law, self.regressor = scenario.law, scenario.regressor
        T = self.types
        self.Header = T['std_msgs/msg/Header']
        self.Time = T['builtin_interfaces/msg/Time']
        self.State = T['suspension_msgs/msg/HalfCarState']
        self.Truth = T['suspension_msgs/msg/PlantTruth']
        self.Cmd = T['suspension_msgs/msg/ActuatorCommand']
        self.Est = T['suspension_msgs/msg/ParameterEstimates']
        self.Road = T['suspension_msgs/msg/RoadProfile']
        self.dt_ns = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.bag.close()

    def _header(self, ns):
        return self.Header(stamp=self.Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id='')

    def _state(self, k, ns, x, u_last, accel=None):
        a = accel if accel is not None else (0.0, 0.0)
        return self.State(header=self._header(ns), step=k, y_c=x[0], y_c_dot=x[1], phi=x[2], phi_dot=x[3],
                          y_1=x[4], y_1_dot=x[5], y_2=x[6], y_2_dot=x[7], u1_applied_last=u_last[0],
                          u2_applied_last=u_last[1], accel_valid=accel is not None, heave_accel=a[0],
                          pitch_accel=a[1])

    def observe(self, k, y, out, rec, r_k, ctrl):
        import numpy as np
        ns = rec.stamp_ns
        w = self.bag.write_msg
        t = ns * 1e-9
        w(self.fq[tn.ROAD], ns, self.Road(header=self._header(ns), distance=self.speed * t, speed=self.speed,
                                      front_elevation=r_k[0], front_velocity=r_k[1], rear_elevation=r_k[2],
                                         rear_velocity=r_k[3]))
        w(self.fq[tn.STATE], ns, self._state(k, ns, y, rec.measured_u_last or rec.u_last, rec.measured_accel))
        o = rec.outputs
        if rec.params is not self.params:
            self.params = rec.params
            self.static = rec.params.static_loads()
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
        w(self.fq[tn.TRUTH], ns, self.Truth(
            header=self._header(ns), step=k, state=self._state(k, ns, rec.state, rec.u_last),
            heave_accel=o[0], pitch_accel=o[1],
            front_deflection=o[2], rear_deflection=o[3], front_deflection_rate=o[4], rear_deflection_rate=o[5],
            front_tyre_load=o[6], rear_tyre_load=o[7], front_static_load=self.static[0],
            rear_static_load=self.static[1], body_mass=self.params.M, body_inertia=self.params.I,
            front_road_elevation=rec.road[0], rear_road_elevation=rec.road[2],
            u1_applied=rec.u1, u2_applied=rec.u2, command_fresh=rec.source == COMMAND_FRESH, command_source=rec.source,
            actuator_limited=bool(rec.limited), road_held=False,
            command_saturated=bool(out.saturated) and rec.source == COMMAND_FRESH,
            command_measurement_rejected=bool(out.rejected) and rec.source == COMMAND_FRESH))
