"""analysis.height_at_equal_area: the reference curve read at a run's primordial area."""
import numpy as np
import pytest

from simulator.analysis import height_at_equal_area


def test_points_on_the_reference_have_no_excess_and_off_it_the_exact_ratio():
    ref_a = np.array([40.0, 20.0, 60.0])          # unordered on purpose
    ref_h = np.array([0.6, 0.2, 1.4])             # 20 -> 0.2, 40 -> 0.6, 60 -> 1.4
    ref, excess = height_at_equal_area([20.0, 50.0, 30.0, 70.0], [0.2, 1.5, 0.2, 2.0], ref_a, ref_h)
    np.testing.assert_allclose(ref[:3], [0.2, 1.0, 0.4])
    np.testing.assert_allclose(excess[:3], [0.0, 0.5, -0.5])
    assert np.isnan(ref[3]) and np.isnan(excess[3])   # outside the reference: no extrapolation


def test_a_reference_that_does_not_rise_is_refused():
    with pytest.raises(ValueError, match="distinct"):
        height_at_equal_area([1.0], [1.0], [1.0, 1.0], [0.1, 0.2])
