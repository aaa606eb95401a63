"""ROS node: the adaptive suspension controller over the pure ``SuspensionController``.

Subscribes to the measured HalfCarState; for each state publishes one ActuatorCommand
stamped with the state's stamp (and step), and every ``estimates_every`` states the
ParameterEstimates. A non-finite or absurd state gets a zero-force command flagged
``measurement_rejected`` and does not touch the estimates.
"""
from __future__ import annotations

import math
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from suspension_common import topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare, schema_params
from suspension_common.timegrid import stamp_to_ns, step_period_ns
from suspension_common.trust import TopicSource
from suspension_msgs.msg import ActuatorCommand, HalfCarState, ParameterEstimates

from .controller import (
    DEFAULT_GAMMA,
    ControllerConfig,
    SuspensionController,
    warm_up,
)
from .gates import StateGate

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


def controller_table(regressor: str = ControllerConfig.regressor) -> list[Param]:
    """Every parameter of the node: the controller's schema, each Gamma defaulting to the regressor's
    tuned one (DEFAULT_GAMMA), then the node's own."""
    gamma = {f'{ch}.Gamma': list(DEFAULT_GAMMA[regressor][i]) for i, ch in enumerate(('heave', 'pitch'))}
    return schema_params(ControllerConfig, gamma) + NODE_PARAMS


class ControllerNode(Node):
    def __init__(self):
        super().__init__('adaptive_suspension_controller')
        # The regressor first: the Gammas' defaults are its tuned ones.
        p = declare(self, [q for q in controller_table() if not q.name.endswith('.Gamma')])
        p.update(declare(self, [q for q in controller_table(p['regressor']) if q.name.endswith('.Gamma')]))
        self.p = p
        self.ctrl = SuspensionController(ControllerConfig.from_params(p))
        warm_up(ControllerConfig.from_params(p))       # first-call costs, not on the first steps of a run
        self.resumed = {}           # t [s] and M_hat, I_hat of the estimates resumed from, for the status
        if p['resume_estimates']:
            self.resume()
        self.estimates_every = p['estimates_every']
        self.add_on_set_parameters_callback(self._on_set)
        self.last_step = None
        self.pub_cmd = self.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)
        self._cmd_msg = ActuatorCommand()
        self.pub_est = self.create_publisher(ParameterEstimates, topics.ESTIMATES, topics.STREAM_QOS)
        self.sources = {t: TopicSource(self, self.create_subscription(HalfCarState, t, cb, topics.LATEST_QOS),
                                       p['plant_node'])
                        for t, cb in ((topics.STATE, self.on_state), (topics.STATE_RETRY, self.on_retry))}
        self.gate = StateGate(step_period_ns(p['rate']))
        self.create_timer(0.2, self.refresh_sources)
        self.last_cmd = None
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
        c = self.ctrl
        if not got:
            self.get_logger().warn('no last estimates within resume_timeout: starting from the initial values')
            return
        m = got[-1]
        n = c.regressor.size
        if m.regressor != c.config.regressor or len(m.w1_hat) != n or len(m.w2_hat) != n:
            self.get_logger().error(f'last estimates are for regressor {m.regressor!r} ({len(m.w1_hat)} weights), '
                                    f'not {c.config.regressor!r}: starting from the initial values')
            return
        hold = round(self.p['resume_hold'] * self.p['rate'])
        c.heave.reset_estimates(list(m.w1_hat), m.theta1_hat, hold)
        c.pitch.reset_estimates(list(m.w2_hat), m.theta2_hat, hold)
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        self.resumed = {'resumed_from_s': t, 'resumed_mass_kg': c.mass_hat, 'resumed_inertia_kgm2': c.inertia_hat}
        self.get_logger().info(f'resumed from the estimates of t = {t:.3f} s: '
                               f'M_hat {c.mass_hat!r} kg, I_hat {c.inertia_hat!r} kg m^2')

    def publish_diagnostics(self):
        """'<node>: controller' on diagnostics: steps, rejected states, saturated commands, what it resumed
        from, and what it refused (untrusted topic, sequence, stamp, jump) with the intruders named."""
        c = self.ctrl
        values = {'last_step': -1 if self.last_step is None else self.last_step, 'steps': c.steps,
                  'rejected_states': c.rejected_count, 'saturated_commands': c.saturated_count, **self.resumed,
                  **{f'refused_{k}': v for k, v in self.gate.refused.items()}, 'gate_restarts': self.gate.restarts}
        for src in self.sources.values():
            values.update(src.status_values())
        refused = sum(src.guard.refused for src in self.sources.values()) + sum(self.gate.refused.values())
        D_ = DiagnosticStatus
        level = D_.ERROR if refused else D_.WARN if c.rejected_count else D_.OK
        st = DiagnosticStatus(level=level, name=f'{self.get_name()}: controller', hardware_id='controller',
                              message=f'law {c.config.law}: {c.rejected_count} state(s) rejected, {refused} refused')
        st.values = [KeyValue(key=k, value=repr(v) if isinstance(v, float) else str(v)) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name == 'estimates_every':
                self.estimates_every = int(prm.value)
        return SetParametersResult(successful=True)

    # --- trust boundary -----------------------------------------------------------------------
    def refresh_sources(self):
        for src in self.sources.values():
            src.refresh()

    def passes_gates(self, msg: HalfCarState, x) -> bool:
        reason = self.gate.check(msg.step, stamp_to_ns(msg.header.stamp), x, self.ctrl.measurement_ok(x))
        if reason is None:
            return True
        self.get_logger().error(f'state refused ({reason}): '
                                f'{self.gate.describe(msg.step, stamp_to_ns(msg.header.stamp), x, reason)}',
                                throttle_duration_sec=1.0)
        return False

    def on_retry(self, msg: HalfCarState):
        """The plant asks again for step k: answer with the command already computed for it."""
        if not self.sources[topics.STATE_RETRY].trusted():
            return
        if self.last_cmd is not None and self.last_cmd.step == msg.step:
            self.pub_cmd.publish(self.last_cmd)
        elif self.last_step is None or msg.step > self.last_step:
            self.take_state(msg)    # the original never arrived

    def on_state(self, msg: HalfCarState):
        if self.sources[topics.STATE].trusted():
            self.take_state(msg)

    def take_state(self, msg: HalfCarState):
        if self.last_step is not None and msg.step == self.last_step:
            return                  # already answered (its retry came first)
        x = (msg.y_c, msg.y_c_dot, msg.phi, msg.phi_dot, msg.y_1, msg.y_1_dot, msg.y_2, msg.y_2_dot)
        if not self.passes_gates(msg, x):
            return
        if self.last_step is not None and msg.step != self.last_step + 1:
            # A missing or repeated sample: the regression over that interval is not valid.
            self.ctrl.heave.forget_previous()
            self.ctrl.pitch.forget_previous()
            self.get_logger().warn(f'state step {msg.step} after {self.last_step}: regression restarted',
                                   throttle_duration_sec=2.0)
        self.last_step = msg.step
        out = self.ctrl.step(x, (msg.u1_applied_last, msg.u2_applied_last))
        if out.rejected:
            self.get_logger().error(f'state at step {msg.step} is non-finite or out of bounds: zero force, '
                                    f'no adaptation ({self.ctrl.rejected_count} so far)', throttle_duration_sec=1.0)
        cmd = self._cmd_msg          # filled in place and reused: publish serialises at once
        cmd.header.stamp.sec, cmd.header.stamp.nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
        cmd.step = msg.step
        cmd.u1, cmd.u2, cmd.u_y, cmd.u_phi = out.u1, out.u2, out.u_y, out.u_phi
        cmd.s1 = out.s1 if math.isfinite(out.s1) else 0.0
        cmd.s2 = out.s2 if math.isfinite(out.s2) else 0.0
        cmd.saturated = out.saturated
        cmd.measurement_rejected = out.rejected
        self.pub_cmd.publish(cmd)
        self.last_cmd = cmd
        if msg.step % self.estimates_every == 0:
            self.pub_est.publish(self.estimates_msg(msg.header.stamp))

    def estimates_msg(self, stamp) -> ParameterEstimates:
        c = self.ctrl
        m = ParameterEstimates()
        m.header.stamp = stamp
        m.law, m.regressor = c.config.law, c.config.regressor
        m.theta1_hat, m.theta2_hat = c.heave.theta_hat, c.pitch.theta_hat
        m.mass_hat, m.inertia_hat = c.mass_hat, c.inertia_hat
        m.w1_hat = c.heave.w_hat.tolist()
        m.w2_hat = c.pitch.w_hat.tolist()
        m.p1_min_eigenvalue = c.heave.min_eigenvalue_P()
        m.p2_min_eigenvalue = c.pitch.min_eigenvalue_P()
        m.heave_excitation, m.pitch_excitation = c.excitation
        m.heave_excited, m.pitch_excited = c.excited
        return m


def main(args=None):
    return run(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
