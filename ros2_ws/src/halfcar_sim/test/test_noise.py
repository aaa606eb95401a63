"""The sensor model against values computed by hand from its definition, and the accelerometers
against the plant's own integration."""
import math

import numpy as np
import pytest
from halfcar_sim.noise import SensorNoise
from halfcar_sim.plant import HalfCar
from halfcar_sim.stepper import PlantStepper

X0 = (0.01, 0.2, 0.005, -0.1, 0.002, 0.3, -0.001, -0.4)
ZERO_ROAD = (0.0,) * 4


def test_bias_scale_quantum_and_delay_follow_their_definition():
    q = [1e-3] * 8
    n = SensorNoise(bias=[0.001] + [0.0] * 7, scale=[1.0, 1.05] + [1.0] * 6, quantum=q, delay=2)
    xs = [tuple(v * (k + 1) for v in X0) for k in range(5)]
    ys = [n.measure(x, k * 1e-3) for k, x in enumerate(xs)]
    # the first two steps measure the first sample, then each sample two steps late
    for k, y in enumerate(ys):
        src = xs[max(0, k - 2)]
        want = [src[0] + 0.001, 1.05 * src[1]] + list(src[2:])
        assert y == pytest.approx([round(w / 1e-3) * 1e-3 for w in want], abs=1e-15)


def test_white_noise_has_its_standard_deviation_and_is_reproducible():
    sig = [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3]
    a, b = SensorNoise(sig, seed=3), SensorNoise(sig, seed=3, force_sigma=20.0)
    ya = np.array([a.measure(X0, 0.0) for _ in range(20000)]) - X0
    yb = []
    for _ in range(20000):
        yb.append(b.measure(X0, 0.0))
        b.forces((100.0, -50.0))            # the force stream does not shift the state stream
    assert np.array_equal(ya + X0, np.array(yb))
    # sample standard deviation within 3 % (20,000 draws: its own spread is 0.5 %)
    assert np.std(ya, axis=0) == pytest.approx(sig, rel=0.03)


def test_force_noise_and_fig10_sine():
    n = SensorNoise(sine_amplitude=0.01, sine_frequency=50.0, force_sigma=20.0, seed=1)
    y = n.measure(X0, 0.005)
    assert y[1] == pytest.approx(X0[1] + 0.01 * math.sin(2 * math.pi * 50.0 * 0.005), abs=1e-15)
    f = np.array([n.forces((100.0, -50.0)) for _ in range(20000)]) - (100.0, -50.0)
    assert np.std(f, axis=0) == pytest.approx([20.0, 20.0], rel=0.03)
    assert abs(np.mean(f[:, 0])) < 4 * 20.0 / math.sqrt(20000)


def test_accelerometers_read_the_body_acceleration_of_the_plant():
    """Noise-free accelerometers against a finite difference of the plant's own velocity: with the
    force held, (x2(k+1) - x2(k-1)) / (2 dt) is the acceleration at t_k to O(dt^2)."""
    plant = HalfCar()
    st = PlantStepper(plant, 1000.0, X0, SensorNoise(accelerometers=True))
    v2, v4, acc = [], [], []
    for _ in range(6):
        st.measured()
        acc.append(st.measured_accelerations())
        v2.append(st.x[1])
        v4.append(st.x[3])
        st.advance(300.0, -200.0, 0, ZERO_ROAD, ZERO_ROAD)
    for k in (2, 3, 4):
        assert acc[k][0] == pytest.approx((v2[k + 1] - v2[k - 1]) / 2e-3, rel=1e-3)
        assert acc[k][1] == pytest.approx((v4[k + 1] - v4[k - 1]) / 2e-3, rel=1e-3)
    assert SensorNoise().accelerations() is None


def test_bad_sensor_values_are_refused_with_the_key():
    with pytest.raises(ValueError, match='noise scale'):
        SensorNoise(scale=[0.0] * 8)
    with pytest.raises(ValueError, match='noise delay'):
        SensorNoise(delay=-1)
    with pytest.raises(ValueError, match='unknown noise key'):
        SensorNoise.from_mapping({'sigmas': [0.0] * 8})
    with pytest.raises(ValueError, match='noise quantum'):
        SensorNoise(quantum=[-1.0] * 8)
