"""The shapes of the buffer force's motion-correction field G (openmm_mpc.buffer.motion_correction).

``"switching"``: in each hybrid layer G = (∫_layer F dq) |dw/dq|, so that G keeps each layer's
potential step and takes w's shape. The integral of G's nodes by the trapezoid rule differs from the
layer's step only by the rule's error on |dw/dq| = (π / 2b) sin(π (q − q0) / b) (cos² switching):
(π h / b)² / 12 relative for nodes h apart, 3.4e-4 at h = 0.01 nm, b = 0.5 nm; the tests allow
twice that. The shape itself, G / |dw/dq|, is the layer's constant to rounding.
"""

import numpy as np
import pytest

from openmm_mpc import FollowAtoms, SlabGeometry, SphereGeometry
from openmm_mpc.buffer.motion_correction import motion_correction_field, switching_shaped_field

SPACING = 0.01


def trapezoid_bound(width):
    return 2 * (np.pi * SPACING / width) ** 2 / 12


def layer_integral(table, grid, start, end):
    """∫ of F's linear interpolant from ``start`` to ``end`` (no wrap), sampled finely."""
    along = np.linspace(start, end, 20001)
    return np.trapezoid(np.interp(along, grid, table), along)


def test_the_sphere_keeps_the_shells_step_with_the_shape_of_w():
    box = (6.0, 6.0, 6.0)
    sphere = SphereGeometry(1.2, 0.5).placed(box)
    grid = np.arange(301) * SPACING
    table = 30.0 * np.sin(2.3 * grid) + 5.0  # any shape, non-zero outside the shell too
    field = switching_shaped_field(table, grid, sphere, box)
    shell = (grid > 1.2) & (grid < 1.7)
    assert np.all(field[~shell] == 0.0)  # nothing outside the layer
    step = layer_integral(table, grid, 1.2, 1.7)
    assert np.trapezoid(field, grid) == pytest.approx(step, rel=trapezoid_bound(0.5))
    depth = (grid[shell] - 1.2) / 0.5
    np.testing.assert_allclose(field[shell], step * np.pi / (2 * 0.5) * np.sin(np.pi * depth), rtol=1e-8)


def test_each_slab_layer_keeps_its_own_step_also_across_the_periodic_edge():
    box = (6.0, 3.0, 3.0)
    slab = SlabGeometry(2.0, 0.5, center=1.2)  # layers [5.7, 0.2] (wrapping) and [2.2, 2.7] in x
    grid = np.arange(601) * SPACING
    table = np.where(grid < 3.0, 12.0, -7.0) + 3.0 * np.cos(2 * np.pi * grid / 6.0)  # periodic: F(0) = F(6)
    field = switching_shaped_field(table, grid, slab, box)
    margin = 1e-9  # nodes on a layer's edge are 2.2 or 2.2 + 4e-16: w's slope there is 0 to 1e-4
    right = (grid > 2.2 - margin) & (grid < 2.7 + margin)
    wrapped = (grid > 5.7 - margin) | (grid < 0.2 + margin)
    assert np.all(field[~(right | wrapped)] == 0.0)
    assert np.trapezoid(field[right], grid[right]) == pytest.approx(layer_integral(table, grid, 2.2, 2.7),
                                                                    rel=trapezoid_bound(0.5))
    high, low = grid > 5.0, grid < 1.0  # the wrapped layer's two pieces, joined
    wrapped_step = layer_integral(table, grid, 5.7, 6.0) + layer_integral(table, grid, 0.0, 0.2)
    pieces = np.trapezoid(field[high], grid[high]) + np.trapezoid(field[low], grid[low])
    assert pieces == pytest.approx(wrapped_step, rel=trapezoid_bound(0.5))
    assert wrapped_step > 0 and layer_integral(table, grid, 2.2, 2.7) > 0


def test_the_table_shape_is_the_plugins_default_and_the_scene_checks_the_name():
    sphere = SphereGeometry(1.0, 0.5).placed((6.0,) * 3)
    assert motion_correction_field("table", np.ones(5), np.arange(5.0), sphere, (6.0,) * 3).size == 0
    assert FollowAtoms(atoms=[0]).motion_correction_shape == "table"
    with pytest.raises(ValueError, match="motion_correction_shape: unknown value 'smooth'"):
        FollowAtoms(atoms=[0], motion_correction_shape="smooth")
