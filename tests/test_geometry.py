"""SlabGeometry: w at known depths, the buffer, periodic images, TOML."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import SlabGeometry
from openmm_mpc.physics.geometry import geometry_from_dict, points_along_x

BOX_X = 11.2
BOX = (BOX_X, 3.5, 3.5)
# The default scene's slab: centre 5.6 nm, w = 1 for |x − 5.6| < 1.05 nm, buffers 1.4 nm wide.
SLAB = SlabGeometry(2.1, 1.4).placed(BOX)


def test_the_centre_defaults_to_the_middle_of_the_box():
    assert SlabGeometry(2.1, 1.4).center is None and SLAB.center == 5.6
    assert SlabGeometry(2.1, 1.4, center=3.0).placed(BOX).center == 3.0  # a given centre is kept


def test_w_at_known_depths_of_the_cos2_switch():
    # depth ξ = (s − 1.05)/1.4: w = cos²(πξ/2); ξ = 1/2 gives cos²(π/4) = 1/2, ξ = 1/3 gives cos²(π/6) = 3/4.
    x = np.array([5.6, 5.6 + 1.0, 5.6 + 1.05 + 0.7, 5.6 - 1.05 - 0.7, 5.6 + 1.05 + 1.4 / 3, 5.6 + 2.45, 0.0])
    w = SLAB.switching_weight(points_along_x(x), BOX)
    np.testing.assert_allclose(w, [1.0, 1.0, 0.5, 0.5, 0.75, 0.0, 0.0], rtol=0, atol=1e-15)
    assert w[-2] == 0.0 and w[-1] == 0.0  # the MPC side is exactly 0, not cos²(π/2) = 3.7e-33


def test_w_follows_the_minimum_image():
    slab = SlabGeometry(2.1, 1.4, center=0.5).placed(BOX)  # the slab straddles x = 0
    x = np.array([0.5 - 1.75, 0.5 + 1.75]) % BOX_X          # half-way into each buffer, one wrapped
    np.testing.assert_allclose(slab.switching_weight(points_along_x(x), BOX), [0.5, 0.5], atol=1e-15)


def test_in_buffer_is_strictly_between_the_edges():
    x = np.array([5.6, 5.6 + 1.05, 5.6 + 1.75, 5.6 + 2.45, 5.6 - 1.75, 9.0])
    assert SLAB.in_buffer(points_along_x(x), BOX).tolist() == [False, False, True, False, True, False]
    # Each layer runs outward from the atomistic edge (5.6 ∓ 1.05) to the MPC edge (5.6 ∓ 2.45).
    left, right = SLAB.buffer_intervals(BOX_X)
    assert left == pytest.approx((4.55, 3.15)) and right == pytest.approx((6.65, 8.05))


def test_no_buffer_is_a_step_and_the_total_width_counts_both_buffers():
    step = SlabGeometry(2.0, 0.0).placed(BOX)
    assert step.switching_weight(points_along_x([5.6 + 0.99, 5.6 + 1.01]), BOX).tolist() == [1.0, 0.0]
    assert SLAB.total_width == pytest.approx(2.1 + 2 * 1.4)


def test_units_bounds_and_toml():
    assert SlabGeometry(21 * unit.angstrom, 1.4).atomistic_width == pytest.approx(2.1)
    with pytest.raises(ValueError, match="^buffer_width:"):
        SlabGeometry(2.1, -0.1)
    with pytest.raises(TypeError, match="^switching:"):
        SlabGeometry(2.1, 1.4, switching="cos2")  # an object with weight(depth), not its name
    data = SLAB.to_dict()
    assert data == {"kind": "slab", "atomistic_width_nm": 2.1, "buffer_width_nm": 1.4, "center_nm": 5.6,
                    "switching": "cos2"}
    assert geometry_from_dict(data) == SLAB
    with pytest.raises(ValueError, match="^geometry.kind:"):
        geometry_from_dict({**data, "kind": "cylinder"})
