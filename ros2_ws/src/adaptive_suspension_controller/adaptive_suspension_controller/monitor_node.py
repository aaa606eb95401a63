"""ROS node: performance monitor over the pure ``PerformanceMonitor``.

Subscribes to the plant's ground truth only (blocks of consecutive steps, each step checked; it
carries the saturation and rejected-measurement flags of the command applied, so the monitor
needs no 1 kHz command subscription); keeps the controller's last estimates on a transient-local topic for a
restarted controller; publishes SuspensionPerformance every ``publish_every`` samples and a
diagnostic_msgs/DiagnosticArray on /diagnostics in the shape diagnostic_updater uses
(one DiagnosticStatus per check, named "<node>: <check>", key/value pairs).
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from suspension_common import blocks, topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare
from suspension_common.timegrid import ns_to_stamp_fields
from suspension_msgs.msg import ParameterEstimates, PlantTruth, PlantTruthBlock, SuspensionPerformance

from .monitor import DEFLECTION_LIMIT, LEVEL_NAMES, MONITORED, WARN_FRACTION, PerformanceMonitor, estimation_status

PARAMS = [
    Param('deflection_limit', DEFLECTION_LIMIT, 'suspension space limit dy_max, eq. (8)', 'm', 1e-4, 10.0,
          read_only=True),
    Param('warn_fraction', WARN_FRACTION, 'WARN above this fraction of a limit', '', 0.01, 0.99),
    Param('publish_every', 10, 'publish SuspensionPerformance every N ground-truth samples', '', 1, 100000),
    Param('diagnostics_period', 0.1, 'simulated time between /diagnostics messages', 's', 1e-3, 3600.0),
]
CHECKS = ('road_holding', 'suspension_space', 'actuation')
COMMAND_FALLBACK = PlantTruth.COMMAND_FALLBACK


def stamp(ns: int) -> Time:
    sec, nanosec = ns_to_stamp_fields(ns)
    return Time(sec=sec, nanosec=nanosec)


class MonitorNode(Node):
    def __init__(self):
        super().__init__('suspension_monitor')
        p = declare(self, PARAMS)
        self.p = p
        self.mon = PerformanceMonitor(p['deflection_limit'], p['warn_fraction'])
        self.add_on_set_parameters_callback(self._on_set)
        self.next_diag_ns = 0
        self.pub_perf = self.create_publisher(SuspensionPerformance, topics.PERFORMANCE, topics.STREAM_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.create_subscription(PlantTruthBlock, topics.TRUTH, self.on_truth, topics.STREAM_QOS)
        # Keep the controller's last estimates (transient local) so that a controller started
        # again after a crash can resume from them (its parameter resume_estimates).
        self.pub_latest = self.create_publisher(ParameterEstimates, topics.ESTIMATES_LATEST, topics.LATCHED_QOS)
        self.last_estimates = None
        self.create_subscription(ParameterEstimates, topics.ESTIMATES, self.on_estimates, topics.STREAM_QOS)

    def on_estimates(self, msg: ParameterEstimates):
        self.last_estimates = msg
        self.pub_latest.publish(msg)

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name in ('publish_every', 'diagnostics_period'):
                self.p[prm.name] = prm.value
            elif prm.name == 'warn_fraction':
                self.mon.warn_fraction = float(prm.value)
        return SetParametersResult(successful=True)

    def on_truth(self, msg: PlantTruthBlock):
        """Check every step of a ground-truth block, in order (a malformed block is dropped and reported)."""
        why = blocks.check(msg, MONITORED)
        if why is not None:
            self.get_logger().error(f'ground-truth block at step {msg.first_step} dropped: {why}',
                                    throttle_duration_sec=2.0)
            return
        mon, every = self.mon, self.p['publish_every']
        mon.period_s = msg.period_ns * 1e-9
        for _, ns, *values in blocks.rows(msg, MONITORED):
            mon.update_monitored(ns * 1e-9, values, COMMAND_FALLBACK)
            if mon.samples % every == 0:
                self.pub_perf.publish(self.performance_msg(stamp(ns)))
            if ns >= self.next_diag_ns:
                self.next_diag_ns = ns + int(self.p['diagnostics_period'] * 1e9)
                self.pub_diag.publish(self.diagnostics_msg(stamp(ns)))

    def performance_msg(self, stamp) -> SuspensionPerformance:
        m, r = self.mon, self.mon.rms()
        out = SuspensionPerformance()
        out.header.stamp = stamp
        out.front_tyre_load_ratio = m.ratios['tyre_load_front']
        out.rear_tyre_load_ratio = m.ratios['tyre_load_rear']
        out.front_deflection_ratio = m.ratios['deflection_front']
        out.rear_deflection_ratio = m.ratios['deflection_rear']
        out.heave_rms, out.pitch_rms = r['heave'], r['pitch']
        out.heave_accel_rms, out.pitch_accel_rms = r['heave_accel'], r['pitch_accel']
        out.peak_front_tyre_load_ratio = m.peak['tyre_load_ratio_front']
        out.peak_rear_tyre_load_ratio = m.peak['tyre_load_ratio_rear']
        out.peak_front_deflection = m.peak['deflection_front']
        out.peak_rear_deflection = m.peak['deflection_rear']
        out.deflection_limit = m.deflection_limit
        out.front_tyre_load_violations = m.violations['tyre_load_front']
        out.rear_tyre_load_violations = m.violations['tyre_load_rear']
        out.front_deflection_violations = m.violations['deflection_front']
        out.rear_deflection_violations = m.violations['deflection_rear']
        out.front_airborne_steps = m.airborne_steps['front']
        out.rear_airborne_steps = m.airborne_steps['rear']
        out.fallback_steps = m.fallback_steps
        out.saturated_steps = m.saturated_steps
        out.samples = m.samples
        return out

    def diagnostics_msg(self, stamp) -> DiagnosticArray:
        arr = DiagnosticArray()
        arr.header.stamp = stamp
        m = self.mon
        values = {
            'road_holding': [('peak |Z_f|/F_f', m.peak['tyre_load_ratio_front']),
                             ('peak |Z_r|/F_r', m.peak['tyre_load_ratio_rear']),
                             ('violations front', m.violations['tyre_load_front']),
                             ('violations rear', m.violations['tyre_load_rear']),
                             ('airborne front [s]', m.airborne_s('front')), ('airborne rear [s]', m.airborne_s('rear')),
                             ('flights front', m.flights['front']), ('flights rear', m.flights['rear'])],
            'suspension_space': [('peak |dy_f| [m]', m.peak['deflection_front']),
                                 ('peak |dy_r| [m]', m.peak['deflection_rear']),
                                 ('limit [m]', m.deflection_limit),
                                 ('violations front', m.violations['deflection_front']),
                                 ('violations rear', m.violations['deflection_rear'])],
            'actuation': [('fallback steps', m.fallback_steps), ('saturated commands', m.saturated_steps),
                          ('rejected measurements', m.rejected_measurements)],
        }
        for check in CHECKS:
            level, text = m.status(check)
            st = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: {check}', message=text,
                                  hardware_id='halfcar')
            st.values = [KeyValue(key=k, value=f'{v:.6g}' if isinstance(v, float) else str(v))
                         for k, v in values[check]]
            st.values.append(KeyValue(key='level', value=LEVEL_NAMES[level]))
            arr.status.append(st)
        e = self.last_estimates
        if e is not None:
            level, text = estimation_status(e.heave_excited, e.pitch_excited, e.mass_hat, e.inertia_hat)
            st = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: estimation', message=text,
                                  hardware_id='halfcar')
            st.values = [KeyValue(key='heave excitation [(m/s^2)^2 s]', value=f'{e.heave_excitation:.3g}'),
                         KeyValue(key='pitch excitation [(rad/s^2)^2 s]', value=f'{e.pitch_excitation:.3g}'),
                         KeyValue(key='level', value=LEVEL_NAMES[level])]
            arr.status.append(st)
        return arr


def main(args=None):
    return run(MonitorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
