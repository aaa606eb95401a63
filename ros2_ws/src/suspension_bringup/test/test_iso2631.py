"""ISO 2631-1 weightings against the standard's tables (Table 3 Wk, Table 4 We)."""
import numpy as np
import pytest
from suspension_bringup.iso2631 import magnitude, weight

FREQS = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
# ISO 2631-1:1997 weighting factors x 1000 at the one-third-octave centre frequencies.
WK_TABLE = [418, 482, 531, 967, 1036, 768]
WE_TABLE = [862, 880, 512, 253, 125, 62.5]


@pytest.mark.parametrize('name,table', [('Wk', WK_TABLE), ('We', WE_TABLE)])
def test_weighting_magnitude_equals_standard_table(name, table):
    np.testing.assert_allclose(magnitude(name, FREQS), np.array(table) / 1000.0, rtol=0.02)


@pytest.mark.parametrize('name', ['Wk', 'We'])
def test_time_domain_filter_has_the_analog_gain(name):
    fs = 1000.0
    t = np.arange(0.0, 30.0, 1 / fs)
    for f in FREQS:
        y = weight(np.sin(2 * np.pi * f * t), fs, name)
        steady = y[len(y) // 2:]
        gain = np.sqrt(2.0 * np.mean(steady ** 2))
        assert gain == pytest.approx(magnitude(name, [f])[0], rel=0.01), f


def test_unknown_weighting_is_refused():
    with pytest.raises(ValueError, match='valid: Wk, We'):
        magnitude('Wd', [1.0])
