"""Baseline controllers to judge the adaptive laws against (pure: numpy and scipy, no ROS).

Each maps the measured state x = [y_c, y_c_dot, phi, phi_dot, y_1, y_1_dot, y_2, y_2_dot] (SI) to the
actuator forces (u1, u2) [N], u1 at the front corner, u2 at the rear, positive pushing the body up
and the wheel down (the plant's eq. (1)). ``SuspensionController`` puts them behind the same
saturation, measurement rejection and node as the paper's laws.

``skyhook``   u_i = -c_sky v_i, v_i the body's vertical velocity at corner i (v_f = y_c_dot + a phi_dot,
              v_r = y_c_dot - b phi_dot, small angles): a damper to an inertial "sky".
``hybrid``    u_i = alpha (-c_sky v_i) + (1 - alpha) c_ground w_i, w_i the wheel velocity: sky- and
              groundhook blended (groundhook: a damper from the wheel to the ground, -c_ground w_i on the
              wheel, which the actuator applies as +c_ground w_i on the body).
``lqr``       u = -K x, K the infinite-horizon LQR gain of the half car linearised about equilibrium
              (the nominal vehicle, Table 2), weights on body accelerations, suspension travel, tyre
              deflection and force (``LqrWeights``); scipy's ``solve_continuous_are``.
``lqr_adaptive`` the same with M and I replaced by the adaptive M_hat, I_hat (the controller's estimator),
              the gain recomputed every ``LQR_UPDATE_EVERY`` steps off the control path: the step that
              takes the new estimates only schedules the solve; ``work`` (called once the step's command
              is out: the node after publishing it, the in-process run right after the step) does one
              Newton-Kleinman iteration each call, the first from the last Riccati solution's gain on the
              new model (each a Lyapunov equation,
              0.2-0.5 ms here, where scipy's Riccati solver takes 16-20 ms; the first call builds the new
              model's matrices), and the gain of the NK_ITERATIONS-th is used from the next step on
              (2 iterations: 1e-9 of the solution; up to NK_EXTRA more while the gain moves by more than
              NK_TOLERANCE; a full solve in one share if it does not converge or stabilise).

Default gains: c_sky = 5000 N s/m, about 0.66 of the critical damping of a front body corner on its
spring (2 sqrt(k m) = 2 sqrt(15000 * 954) = 7570 N s/m, 954 kg = M b / (a + b)); c_ground = 2000 N s/m;
alpha = 0.5.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from suspension_common.schema import check, spec
from suspension_common.vehicle import PHI_DOT, TABLE2, Y_1_DOT, Y_2_DOT, Y_C_DOT

BASELINES = ('skyhook', 'hybrid', 'lqr', 'lqr_adaptive')
LQR_UPDATE_EVERY = 500      # [steps] lqr_adaptive: how often the gain follows M_hat, I_hat
NK_ITERATIONS = 2           # Newton-Kleinman iterations per gain update (each from the last)
NK_EXTRA = 4                # more iterations (one per share) while the gain still moves by more than
NK_TOLERANCE = 1e-6         # this share of its largest entry


@dataclass(frozen=True)
class NominalModel:
    """The vehicle as a model-based baseline knows it: Table 2 of the paper (SI), the dampers linear at the
    mean of extension and compression (1350 N s/m), the cubic spring terms left out (zero slope at
    equilibrium)."""

    M: float = TABLE2.M
    I: float = TABLE2.I
    m_f: float = TABLE2.m_f
    m_r: float = TABLE2.m_r
    k_f: float = TABLE2.k_f1
    k_r: float = TABLE2.k_r1
    kt_f: float = TABLE2.k_f2
    kt_r: float = TABLE2.k_r2
    c_f: float = 0.5 * (TABLE2.b_e + TABLE2.b_c)
    c_r: float = 0.5 * (TABLE2.b_e + TABLE2.b_c)
    ct_f: float = TABLE2.b_f2
    ct_r: float = TABLE2.b_r2
    a: float = TABLE2.a
    b: float = TABLE2.b


@dataclass(frozen=True)
class LqrWeights:
    """Inverse squares of the acceptable sizes (Bryson's rule): body heave acceleration 1 m/s^2, pitch
    acceleration 1 rad/s^2, suspension travel 0.1 m (the limit of eq. (8)), wheel displacement 0.032 m,
    actuator force 5000 N.

    The controller does not see the road, so the "tyre deflection" it can weigh is the wheel's
    displacement from equilibrium: weighted hard (1/(0.005 m)^2 was tried) it makes the LQR hold the
    wheels still against the road, with 0.19 m of suspension travel and more body acceleration than
    passive on ISO C at 60 km/h; at 1/(0.032 m)^2 heave and pitch acceleration fall to 21 % and 7 % of
    passive with 0.040 m peak travel (10 s, docs/baselines.md)."""

    heave_accel: float = 1.0
    pitch_accel: float = 1.0
    travel: float = 1.0 / 0.1 ** 2
    tyre: float = 1.0e3
    force: float = 1.0 / 5000.0 ** 2


def body_corner_velocities(x, a: float, b: float) -> tuple[float, float]:
    """(front, rear) vertical velocity of the body over each axle [m/s] (small pitch angles)."""
    return x[Y_C_DOT] + a * x[PHI_DOT], x[Y_C_DOT] - b * x[PHI_DOT]


def skyhook(x, a: float, b: float, c_sky: float) -> tuple[float, float]:
    v_f, v_r = body_corner_velocities(x, a, b)
    return -c_sky * v_f, -c_sky * v_r


def hybrid(x, a: float, b: float, c_sky: float, c_ground: float, alpha: float) -> tuple[float, float]:
    v_f, v_r = body_corner_velocities(x, a, b)
    return (alpha * -c_sky * v_f + (1.0 - alpha) * c_ground * x[Y_1_DOT],
            alpha * -c_sky * v_r + (1.0 - alpha) * c_ground * x[Y_2_DOT])


def state_space(m: NominalModel) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of dx/dt = A x + B u about equilibrium, x in the plant's order, u = (u1, u2)."""
    a, b = m.a, m.b
    # Suspension force on the body per unit (deflection or rate): dy_f = y_c + a phi - y_1,
    # dy_r = y_c - b phi - y_2; generalised coordinates q = (y_c, phi, y_1, y_2).
    Sf = np.array([1.0, a, -1.0, 0.0])
    Sr = np.array([1.0, -b, 0.0, -1.0])
    K = m.k_f * np.outer(Sf, Sf) + m.k_r * np.outer(Sr, Sr) + np.diag([0.0, 0.0, m.kt_f, m.kt_r])
    C = m.c_f * np.outer(Sf, Sf) + m.c_r * np.outer(Sr, Sr) + np.diag([0.0, 0.0, m.ct_f, m.ct_r])
    Minv = np.diag([1.0 / m.M, 1.0 / m.I, 1.0 / m.m_f, 1.0 / m.m_r])
    Bq = np.column_stack([Sf, Sr])          # u1 acts along Sf, u2 along Sr
    A = np.zeros((8, 8))
    B = np.zeros((8, 2))
    pos, vel = [0, 2, 4, 6], [1, 3, 5, 7]
    A[np.ix_(pos, vel)] = np.eye(4)
    A[np.ix_(vel, pos)] = -Minv @ K
    A[np.ix_(vel, vel)] = -Minv @ C
    B[vel, :] = Minv @ Bq
    return A, B


def lqr_matrices(m: NominalModel, w: LqrWeights):
    """(A, B, Q, R, N) of the cost integral of z' W z with z = Cz x + Dz u: body accelerations (rows of
    A x + B u), suspension travels, tyre deflections (wheel displacements: the road is a disturbance
    the controller does not see) and the forces."""
    A, B = state_space(m)
    Cz = np.zeros((6, 8))
    Dz = np.zeros((6, 2))
    Cz[0], Dz[0] = A[1], B[1]           # heave acceleration
    Cz[1], Dz[1] = A[3], B[3]           # pitch acceleration
    Cz[2, [0, 2, 4]] = 1.0, m.a, -1.0   # front travel
    Cz[3, [0, 2, 6]] = 1.0, -m.b, -1.0  # rear travel
    Cz[4, 4] = Cz[5, 6] = 1.0           # tyre deflections
    W = np.diag([w.heave_accel, w.pitch_accel, w.travel, w.travel, w.tyre, w.tyre])
    Q = Cz.T @ W @ Cz
    N = Cz.T @ W @ Dz
    R = Dz.T @ W @ Dz + w.force * np.eye(2)
    return A, B, Q, R, N


def lqr_gain(m: NominalModel, w: LqrWeights) -> np.ndarray:
    """K (2 x 8) minimising the integral of z' W z + w_force |u|^2 for u = -K x."""
    return lqr_solution(m, w)[0]


def lqr_solution(m: NominalModel, w: LqrWeights) -> tuple[np.ndarray, np.ndarray]:
    """(K, P): the gain and the stabilising solution P of the Riccati equation (scipy)."""
    import scipy.linalg
    A, B, Q, R, N = lqr_matrices(m, w)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    return np.linalg.solve(R, B.T @ P + N.T), P


def _stabilises(mats, K) -> bool:
    """True if u = -K x stabilises (A, B) (every closed-loop eigenvalue in the left half plane)."""
    A, B = mats[0], mats[1]
    return bool(np.all(np.isfinite(K)) and np.max(np.linalg.eigvals(A - B @ K).real) < 0.0)


def newton_kleinman_step(mats, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Newton-Kleinman iteration for (A, B, Q, R, N) = ``mats`` from a stabilising gain K: P the cost of
    u = -K x (the Lyapunov equation (A - BK)' P + P (A - BK) + Q - NK - K'N' + K'RK = 0), then the gain
    R^-1 (B'P + N'). Converges quadratically to the Riccati solution; returns (K_next, P)."""
    import scipy.linalg
    A, B, Q, R, N = mats
    Ac = A - B @ K
    P = scipy.linalg.solve_continuous_lyapunov(Ac.T, -(Q + K.T @ R @ K - N @ K - K.T @ N.T))
    return np.linalg.solve(R, B.T @ P + N.T), P


@dataclass
class BaselineGains:
    """The baselines' settings (ControllerConfig carries one)."""

    c_sky: float = spec(5000.0, name='skyhook_c', description='skyhook and hybrid: the body-to-sky damper of each '
                        'corner', unit='N s/m', min=0.0, max=1e6)
    c_ground: float = spec(2000.0, name='groundhook_c', description='hybrid: the wheel-to-ground damper of each '
                           'corner', unit='N s/m', min=0.0, max=1e6)
    alpha: float = spec(0.5, name='hybrid_alpha', description='hybrid: the skyhook share (1: skyhook, 0: '
                        'groundhook)', min=0.0, max=1.0)
    weights: LqrWeights = spec(default_factory=LqrWeights, name='lqr_weights', packed=True, min=0.0, length=(5,),
                               description='lqr: weights of heave accel [(m/s^2)^-2], pitch accel [(rad/s^2)^-2], '
                               'travel [m^-2], tyre deflection [m^-2], force [N^-2]')
    model: NominalModel = field(default_factory=NominalModel)

    def validate(self):
        check(self, 'controller ')


class Baseline:
    """One baseline law, stepped like the adaptive channels: ``forces(x, mass_hat, inertia_hat)``."""

    def __init__(self, law: str, gains: BaselineGains, a: float, b: float):
        if law not in BASELINES:
            raise ValueError(f'baseline {law!r} is not valid; valid: {", ".join(BASELINES)}')
        gains.validate()
        self.law, self.g, self.a, self.b = law, gains, a, b
        self.model = dataclasses.replace(gains.model, a=a, b=b)
        self.K, self.P = lqr_solution(self.model, gains.weights) if law.startswith('lqr') else (None, None)
        self.steps = 0
        self._solve = None          # a gain update under way: [matrices, gain iterate, iterations left]
        self.updates = 0            # gains installed by the updates
        self.fallbacks = 0          # updates whose iterations did not stabilise (a full solve instead)

    @property
    def has_work(self) -> bool:
        """True while a gain update waits for ``work``."""
        return self._solve is not None

    def work(self):
        """One Newton-Kleinman iteration of the scheduled update (off the control path); the last installs
        the gain. If the iterate does not stabilise the new model (a large jump of the estimates) the
        update is a full Riccati solve instead."""
        target, mats, K, left = self._solve
        if mats is None:        # the first call builds the new model's matrices (0.3 ms), the next ones iterate
            mats = lqr_matrices(target, self.g.weights)
            # the first iterate: the last Riccati solution's gain on the new model (closer than the last gain),
            # if it stabilises the new model (Newton-Kleinman needs a stabilising start), else the last gain
            K0 = np.linalg.solve(mats[3], mats[1].T @ self.P + mats[4].T)
            self._solve = [target, mats, K0 if _stabilises(mats, K0) else self.K, left]
            return
        try:
            K_next, P = newton_kleinman_step(mats, K)
        except (ValueError, np.linalg.LinAlgError):
            K_next = P = None
        ok = K_next is not None and np.all(np.isfinite(K_next))
        converged = ok and np.abs(K_next - K).max() <= NK_TOLERANCE * np.abs(K_next).max()
        if ok and (left > 1 or (not converged and left > 1 - NK_EXTRA)):
            self._solve = [target, mats, K_next, left - 1]      # more shares: the count, then to the tolerance
            return
        self._solve = None
        if not (ok and converged and _stabilises(mats, K_next)):
            # a full solve in one share (16-20 ms here: late commands in real time); seen in no test run
            self.fallbacks += 1
            import scipy.linalg
            A, B, Q, R, N = mats
            P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
            K_next = np.linalg.solve(R, B.T @ P + N.T)
        self.K, self.P = K_next, P
        self.updates += 1

    def forces(self, x, mass_hat: float | None = None, inertia_hat: float | None = None) -> tuple[float, float]:
        g = self.g
        if self.law == 'skyhook':
            return skyhook(x, self.a, self.b, g.c_sky)
        if self.law == 'hybrid':
            return hybrid(x, self.a, self.b, g.c_sky, g.c_ground, g.alpha)
        if self.law == 'lqr_adaptive' and self.steps % LQR_UPDATE_EVERY == 0 and self.steps:
            # scheduled, not solved here: ``work`` iterates once the command is out
            self._solve = [dataclasses.replace(self.model, M=mass_hat, I=inertia_hat), None, None, NK_ITERATIONS]
        self.steps += 1
        u = -(self.K @ np.asarray(x, dtype=float))
        return float(u[0]), float(u[1])
