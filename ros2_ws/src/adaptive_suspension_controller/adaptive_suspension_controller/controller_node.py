"""ROS node: the adaptive suspension controller, a thin adapter over the pure ``ControllerComponent``.

Subscribes to the measured HalfCarState; for each state publishes one ActuatorCommand
stamped with the state's stamp (and step), and every ``estimates_every`` states the
ParameterEstimates. A non-finite or absurd state gets a zero-force command flagged
``measurement_rejected`` and does not touch the estimates.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from suspension_common import topics
from suspension_common.node_main import log_record, run
from suspension_common.params import Param, declare, schema_params
from suspension_common.status import ERROR, WARN
from suspension_common.timegrid import ns_to_stamp_fields, stamp_to_ns, step_period_ns
from suspension_common.trust import TopicSource
from suspension_msgs.msg import ActuatorCommand, HalfCarState, ParameterEstimates

from .component import CommandOut, ControllerComponent, EstimatesDue, EstimatesOut, WorkDue
from .controller import ControllerConfig, default_gamma, warm_up
from .regressors import NNBasis

# The node's own parameters; the controller's come from its schema (ControllerConfig), written there once.
NODE_PARAMS = [
    Param('resume_estimates', False, 'start from the last published estimates (kept by the monitor on '
          '/suspension/estimates/latest) instead of theta1_0, theta2_0 and zero weights', read_only=True),
    Param('resume_timeout', 10.0, 'how long to wait for those estimates at start (discovery under load can '
          'take a few seconds)', 's', 0.0, 600.0, read_only=True),
    Param('resume_hold', 1.0, 'after resuming, hold the estimates this long while P and Q fill again', 's',
          0.0, 600.0, read_only=True),
    Param('diagnostics_period', 1.0, 'wall time between status messages on diagnostics', 's', 0.01, 3600.0,
          read_only=True),
    Param('plant_node', 'halfcar_sim', 'the only node whose states (and retries) are taken, in this '
          'node\'s namespace', read_only=True),
    Param('monitor_node', 'suspension_monitor', 'the only node whose kept estimates a resume takes', read_only=True),
]


def controller_table(regressor: str = ControllerConfig.regressor, nn: NNBasis | None = None) -> list[Param]:
    """Every parameter of the node: the controller's schema, each Gamma defaulting to the regressor's
    tuned one (``default_gamma``: nn's sized by its basis ``nn``), then the node's own."""
    gamma = {f'{ch}.Gamma': list(default_gamma(regressor, nn)[i]) for i, ch in enumerate(('heave', 'pitch'))}
    return schema_params(ControllerConfig, gamma) + NODE_PARAMS


class ControllerNode(Node):
    """Parameters, topics and messages around the pure ControllerComponent."""

    def __init__(self):
        super().__init__('adaptive_suspension_controller')
        # The regressor first: the Gammas' defaults are its tuned ones.
        p = declare(self, [q for q in controller_table() if not q.name.endswith('.Gamma')])
        nn = ControllerConfig.from_params(p).nn
        p.update(declare(self, [q for q in controller_table(p['regressor'], nn) if q.name.endswith('.Gamma')]))
        self.p = p
        config = ControllerConfig.from_params(p)
        self.core = ControllerComponent(config, step_period_ns(p['rate']))
        self.core.defer_estimates = True     # the command first, then the estimates (deliver)
        warm_up(config)       # first-call costs, not on the first steps of a run
        if p['resume_estimates']:
            self.resume()
        self.add_on_set_parameters_callback(self._on_set)
        self.pub_cmd = self.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)
        self._cmd_msg = ActuatorCommand()
        self.pub_est = self.create_publisher(ParameterEstimates, topics.ESTIMATES, topics.STREAM_QOS)
        self.sources = {t: TopicSource(self, self.create_subscription(HalfCarState, t, cb, topics.LATEST_QOS),
                                       p['plant_node'])
                        for t, cb in ((topics.STATE, self.on_state), (topics.STATE_RETRY, self.on_retry))}
        # The plant's clock (from the plant only): a state far ahead of it is refused (gates.StateGate).
        self.sources[topics.CLOCK] = TopicSource(
            self, self.create_subscription(Clock, topics.CLOCK, self.on_clock, topics.CLOCK_QOS), p['plant_node'])
        self._dt_ns = step_period_ns(p['rate'])
        self.create_timer(0.2, self.refresh_sources)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.create_timer(p['diagnostics_period'], self.publish_diagnostics)
        self.get_logger().info(f'law {p["law"]}, regressor {p["regressor"]}, {p["rate"]:g} Hz')

    def resume(self):
        """Take W_hat from the last estimates the monitor kept; keep the initial values if none."""
        got = []
        # A helper node of its own: this node is spun by the node's executor only.
        helper = rclpy.create_node(f'{self.get_name()}_resume', context=self.context, start_parameter_services=False)
        # The monitor's only: the latched message may come before the graph names its publisher; it
        # is kept and counts once the graph names the monitor (TopicSource.admit / flush).
        sub = helper.create_subscription(ParameterEstimates, topics.ESTIMATES_LATEST,
                                         lambda m: got.extend(src.admit(m)), topics.LATCHED_QOS)
        src = TopicSource(helper, sub, self.p['monitor_node'])
        deadline = time.monotonic() + self.p['resume_timeout']
        try:
            while not got and time.monotonic() < deadline:
                rclpy.spin_once(helper, timeout_sec=0.05)
                got.extend(src.flush())
        finally:
            helper.destroy_node()
        if not got:
            self.get_logger().warn('no last estimates within resume_timeout: starting from the initial values')
            return
        m = got[-1]
        kept = SimpleNamespace(regressor=m.regressor, w1_hat=list(m.w1_hat), w2_hat=list(m.w2_hat),
                               theta1_hat=m.theta1_hat, theta2_hat=m.theta2_hat, t=stamp_to_ns(m.header.stamp) * 1e-9)
        self._log([self.core.resume(kept, self.p['resume_hold'])])

    def publish_diagnostics(self):
        """'<node>: controller' on diagnostics: steps, rejected states, saturated commands, what it resumed
        from, and what it refused (untrusted topic, sequence, stamp, jump) with the intruders named."""
        guarded = sum(src.guard.refused for src in self.sources.values())
        level, _, text, values = self.core.status(guarded)
        for src in self.sources.values():
            values.update(src.status_values())
        D_ = DiagnosticStatus
        st = DiagnosticStatus(level={ERROR: D_.ERROR, WARN: D_.WARN}.get(level, D_.OK),
                              name=f'{self.get_name()}: controller', hardware_id='controller', message=text)
        st.values = [KeyValue(key=k, value=repr(v) if isinstance(v, float) else str(v)) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name == 'estimates_every':
                self.core.estimates_every = int(prm.value)
        return SetParametersResult(successful=True)

    # --- trust boundary -----------------------------------------------------------------------
    def refresh_sources(self):
        for src in self.sources.values():
            src.refresh()

    def on_retry(self, msg: HalfCarState):
        """The plant asks again for step k: answer with the command already computed for it."""
        if self.sources[topics.STATE_RETRY].trusted():
            self.deliver(self.core.on_retry(msg.step, stamp_to_ns(msg.header.stamp), _state(msg),
                                            (msg.u1_applied_last, msg.u2_applied_last), _accel(msg)))

    def on_clock(self, msg: Clock):
        if self.sources[topics.CLOCK].trusted():
            self._log(self.core.on_clock(stamp_to_ns(msg.clock) // self._dt_ns))

    def on_state(self, msg: HalfCarState):
        if self.sources[topics.STATE].trusted():
            self.deliver(self.core.on_state(msg.step, stamp_to_ns(msg.header.stamp), _state(msg),
                                            (msg.u1_applied_last, msg.u2_applied_last), _accel(msg)))

    # --- the component's records ------------------------------------------------------------------
    def deliver(self, records):
        for rec in records:
            kind = type(rec)
            if kind is CommandOut:
                self.pub_cmd.publish(fill_command(self._cmd_msg, rec))  # filled in place: publish serialises
            elif kind is EstimatesDue:      # after the command above: computed now, off its path
                self.pub_est.publish(fill_estimates(ParameterEstimates(), self.core.estimates(rec.stamp_ns)))
            elif kind is EstimatesOut:
                self.pub_est.publish(fill_estimates(ParameterEstimates(), rec))
            elif kind is WorkDue:           # after the command above: a gain update's share
                self.core.ctrl.work()
            else:
                self._log([rec])

    def _log(self, records):
        for rec in records:
            log_record(self.get_logger(), rec)


def _state(msg: HalfCarState) -> tuple:
    return (msg.y_c, msg.y_c_dot, msg.phi, msg.phi_dot, msg.y_1, msg.y_1_dot, msg.y_2, msg.y_2_dot)


def _accel(msg: HalfCarState) -> tuple | None:
    """The body accelerometers' reading (heave [m/s^2], pitch [rad/s^2]), None when the plant has none."""
    return (msg.heave_accel, msg.pitch_accel) if msg.accel_valid else None


def fill_command(msg: ActuatorCommand, rec: CommandOut) -> ActuatorCommand:
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_stamp_fields(rec.stamp_ns)
    msg.step = rec.step
    msg.u1, msg.u2, msg.u_y, msg.u_phi, msg.s1, msg.s2 = rec.u1, rec.u2, rec.u_y, rec.u_phi, rec.s1, rec.s2
    msg.saturated, msg.measurement_rejected = rec.saturated, rec.measurement_rejected
    return msg


def fill_estimates(msg: ParameterEstimates, rec: EstimatesOut) -> ParameterEstimates:
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_stamp_fields(rec.stamp_ns)
    for name in EstimatesOut._fields[1:]:
        value = getattr(rec, name)
        setattr(msg, name, list(value) if isinstance(value, tuple) else value)
    return msg


def prewarm():
    """For the fork server (suspension_common/forkserver.py): the default controller's kernels and LAPACK's
    buffers loaded before the fork (the node's own warm_up then costs about a millisecond)."""
    warm_up(ControllerConfig())


def main(args=None):
    return run(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
