"""The shape of the buffer force's motion correction U = τ v·G (native BufferForce.setMotionCorrectionTable).

A region that moves drags the fluid it passes; the correction adds, in the hybrid layers, a potential
linear in the region's velocity v. Its field G, on the table's nodes, has one of these shapes:

``"table"``
    G = F, the buffer force's own table (the plugin's default: an empty field).
``"switching"``
    In each hybrid layer, the layer's integral of F spread along the switching weight's slope,
    G(q) = (∫_layer F dq) |dw/dq|: the same potential step across the layer as ``"table"``, with the
    smooth shape of w instead of the iterated table's (docs/theory.md §8.1). Where the buffer force
    reaches into the core (``core_reach``), the layer's integral runs over that reach too: the step
    is the whole force's, still spread along w's slope, i.e. over the shell.
"""

import numpy as np

#: Half the step (nm) of the central difference that gives dw/dq at the nodes: w is smooth, and its
#: rounding (1e-16) over the step leaves 1e-10 of the slope.
SLOPE_STEP = 1e-6
#: Points per layer of the trapezoid integral of F's interpolant (kinks only at the table's nodes, so
#: its error is far below the table's own spacing error).
LAYER_SAMPLES = 4001


def switching_weight_slope(geometry, grid, box_lengths):
    """|dw/dq| (1/nm) at the coordinates ``grid`` (nm) of ``geometry``'s table."""
    grid = np.asarray(grid, dtype=float)
    ahead = geometry.switching_weight(geometry.points_at(grid + SLOPE_STEP), box_lengths)
    behind = geometry.switching_weight(geometry.points_at(grid - SLOPE_STEP), box_lengths)
    return np.abs(ahead - behind) / (2 * SLOPE_STEP)


def _layers(geometry, extent, core_reach):
    """Each hybrid layer (widened ``core_reach`` nm into the core) as (start, length) in +q, nm."""
    width = geometry.reached_layer(core_reach)[1]
    layers = []
    for start, end in geometry.buffer_intervals(extent, core_reach):
        if geometry.periodic_coordinate:  # a slab's layer runs outward from the core, in -x on its left: take it in +x
            forward, backward = (end - start) % extent, (start - end) % extent
            if abs(backward - width) < abs(forward - width):
                start, end = end, start
            layers.append((start, (end - start) % extent))
        else:
            layers.append((start, end - start))
    return layers


def switching_shaped_field(table, grid, geometry, box_lengths, core_reach=0.0):
    """G (kJ/mol/nm) on ``grid``: in each hybrid layer of ``geometry``, (∫_layer F dq) |dw/dq|; 0 elsewhere.

    Parameters
    ----------
    table, grid : array-like
        F (kJ/mol/nm) on the table's uniform nodes ``grid`` (nm, from 0 to the coordinate's extent).
    geometry : SlabGeometry or SphereGeometry
        The placed geometry; its ``buffer_intervals`` are the layers.
    box_lengths : sequence of 3 float
        Box edges, nm.
    core_reach : float
        How far (nm) the buffer force reaches into the core, the integral with it. Default 0.

    Examples
    --------
    >>> from openmm_mpc import SphereGeometry
    >>> box = (6.0,) * 3
    >>> sphere = SphereGeometry(1.0, 0.5).placed(box)
    >>> grid = np.linspace(0.0, 3.0, 301)
    >>> field = switching_shaped_field(np.full(301, 4.0), grid, sphere, box)
    >>> round(float(np.trapezoid(field, grid)), 2)  # the integral over the shell, 4 × 0.5 (less 3e-4: nodes)
    2.0
    """
    table = np.asarray(table, dtype=float)
    grid = np.asarray(grid, dtype=float)
    extent = float(grid[-1])
    periodic = geometry.periodic_coordinate
    slope = switching_weight_slope(geometry, grid, box_lengths)
    field = np.zeros_like(table)
    # The step over each layer with the reach, spread over the same layer without it (w's slope is 0 in the core).
    for (start, length), (shell_start, shell_length) in zip(_layers(geometry, extent, core_reach),
                                                            _layers(geometry, extent, 0.0)):
        along = start + np.linspace(0.0, length, LAYER_SAMPLES)
        at = np.mod(along, extent) if periodic else along
        step = np.trapezoid(np.interp(at, grid, table), along)
        offset = np.mod(grid - shell_start, extent) if periodic else grid - shell_start
        inside = (offset > 0.0) & (offset < shell_length)
        field[inside] = step * slope[inside]
    return field


def _table_field(table, grid, geometry, box_lengths, core_reach=0.0):
    return np.zeros(0)  # the plugin's default: the table itself


#: The field of each shape; a new shape is one function here.
MOTION_CORRECTION_FIELDS = {"table": _table_field, "switching": switching_shaped_field}
MOTION_CORRECTION_SHAPES = tuple(MOTION_CORRECTION_FIELDS)


def motion_correction_field(shape, table, grid, geometry, box_lengths, core_reach=0.0):
    """G for ``BufferForce.setMotionCorrectionTable`` of the named ``shape`` (empty for ``"table"``)."""
    return MOTION_CORRECTION_FIELDS[shape](table, grid, geometry, box_lengths, core_reach)
