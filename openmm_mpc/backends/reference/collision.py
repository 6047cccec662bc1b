"""The MPC collision (SRD, random axis) in vectorised NumPy.

This is the executable definition of the collision: the native backend reproduces it from the
same counter-based random numbers (openmm_mpc.physics.philox), so the two can be compared
exactly (to a few ulp where the thermostat's Gamma draws are involved).
"""

import dataclasses

import numpy as np

from openmm_mpc.physics.philox import DOMAIN_COLLISION, DOMAIN_GRID_SHIFT, DOMAIN_THERMOSTAT_PASS, GLOBAL_INDEX, gamma_variates, uniforms


@dataclasses.dataclass
class CollisionStats:
    """What one collision did."""

    occupied_cells: int
    candidate_cells: int
    collided_cells: int
    collided_particles: int


def grid_shift(seed, collision_index, cell_size):
    """The random grid shift of collision ``collision_index``: uniform in [0, a)³, nm."""
    return uniforms(seed, GLOBAL_INDEX, collision_index, 0, DOMAIN_GRID_SHIFT)[:3] * cell_size


def assign_cells(positions, box_lengths, cell_size, shift):
    """Flat cell index of each particle on the grid shifted by ``shift``, and the grid shape."""
    box_lengths = np.asarray(box_lengths, dtype=float)
    cells_per_edge = np.rint(box_lengths / cell_size).astype(np.int64)
    shifted = np.mod(positions + shift, box_lengths)
    indices = np.minimum((shifted / cell_size).astype(np.int64), cells_per_edge - 1)
    flat = indices[:, 0] + cells_per_edge[0] * (indices[:, 1] + cells_per_edge[1] * indices[:, 2])
    return flat, cells_per_edge, shifted


def random_axes(u_cos, u_phi):
    """Unit vectors uniform on the sphere from two uniforms each: cos θ = 2u − 1, φ = 2π u'."""
    cos_theta = 2.0 * u_cos - 1.0
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - cos_theta**2))
    phi = 2.0 * np.pi * u_phi
    return np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), cos_theta], axis=1)


def rotate(vectors, axes, angle):
    """Rotate each row of ``vectors`` by ``angle`` about the matching unit row of ``axes`` (Rodrigues)."""
    cos_a, sin_a = np.cos(angle), np.sin(angle)
    along = np.sum(vectors * axes, axis=1, keepdims=True)
    return cos_a * vectors + sin_a * np.cross(axes, vectors) + (1.0 - cos_a) * along * axes


def collide(positions, velocities, masses, box_lengths, collision, seed, collision_index,
            geometry=None, weights=None, kT=None, thermostat_pass=False):
    """One SRD collision step; returns the new velocities and a :class:`CollisionStats`.

    With ``thermostat_pass`` it is instead one of the thermostat's passes between collisions
    (``MBSThermostat.interval``): nothing rotates; the cells with 0 < P < 1 (with ``buffer_cells``)
    and with P = 0 (with ``atomistic_cells``) are rescaled; cells with P = 1 are untouched; the
    grid shift and the Gamma draws come from their own stream, keyed on ``collision_index``, which
    is then the MD step. Its stats count the rescaled cells as candidates and none as collided.

    Parameters
    ----------
    positions, velocities : numpy.ndarray, shape (N, 3)
        nm and nm/ps; positions need not be wrapped.
    masses : numpy.ndarray, shape (N,)
        amu.
    box_lengths : sequence of 3 float
        nm; each a whole number of cells.
    collision : openmm_mpc.physics.collision.SRDCollision
        Cell size, rotation angle and thermostat.
    seed, collision_index : int
        Key and counter of the random numbers.
    geometry : SlabGeometry, SphereGeometry or None
        With a geometry, a cell's collision probability is 1 − w(r_cm) at its centre of mass;
    weights : numpy.ndarray or None
        otherwise 1 − (mass-weighted mean of the particles' ``weights``).
    kT : float or None
        k_B T of the thermostat, kJ/mol (required when ``collision.thermostat`` is set).
    """
    a = collision.cell_size
    thermostat = collision.thermostat
    if thermostat_pass:
        if thermostat is None or not thermostat.passes_between_collisions:
            raise ValueError("thermostat_pass: the collision's thermostat has no passes between collisions")
        shift = uniforms(seed, GLOBAL_INDEX, collision_index, 0, DOMAIN_THERMOSTAT_PASS)[:3] * a
    else:
        shift = grid_shift(seed, collision_index, a)
    flat, cells_per_edge, shifted = assign_cells(positions, box_lengths, a, shift)
    n_cells = int(np.prod(cells_per_edge))
    counts = np.bincount(flat, minlength=n_cells)
    cell_mass = np.bincount(flat, weights=masses, minlength=n_cells)
    occupied = counts > 0

    # Collision probability per cell; only cells with >= 2 particles and P > 0 are visited (and, with
    # an atomistic-cell thermostat, those with P = 0, to be rescaled).
    if geometry is not None:
        r_cm = np.zeros((n_cells, 3))
        for k in range(3):
            r_cm[occupied, k] = (np.bincount(flat, weights=masses * shifted[:, k], minlength=n_cells)[occupied]
                                 / cell_mass[occupied])
        cell_weight = geometry.switching_weight(r_cm - shift, box_lengths)
    else:
        cell_weight = np.zeros(n_cells)
        cell_weight[occupied] = np.bincount(flat, weights=masses * weights, minlength=n_cells)[occupied] / cell_mass[occupied]
    probability = 1.0 - cell_weight
    atomistic = thermostat is not None and thermostat.atomistic_cells
    if thermostat_pass:
        buffer = (probability > 0.0) & (probability < 1.0)
        rescaled = (counts >= 2) & ((buffer & thermostat.buffer_cells) | (~(probability > 0.0) & atomistic))
        return _rescale_cells(np.nonzero(rescaled)[0], None, None, flat, counts, cell_mass, velocities, masses,
                              collision, seed, collision_index, DOMAIN_THERMOSTAT_PASS, kT,
                              CollisionStats(int(occupied.sum()), int(rescaled.sum()), 0, 0))
    candidates = np.nonzero((counts >= 2) & ((probability > 0.0) | atomistic))[0]
    u = uniforms(seed, candidates.astype(np.uint64), collision_index, 0, DOMAIN_COLLISION)
    accepted = u[2] < probability[candidates]
    # Cells whose velocities change: the colliding ones, with a buffer-cell thermostat also the
    # non-colliding cells with 0 < P < 1, and with an atomistic-cell one the cells with P = 0
    # (both rescaled without rotation).
    touched = accepted.copy()
    if thermostat is not None and thermostat.buffer_cells:
        touched |= (probability[candidates] > 0.0) & (probability[candidates] < 1.0)
    if atomistic:
        touched |= ~(probability[candidates] > 0.0)
    stats = CollisionStats(int(occupied.sum()), int(np.sum(probability[candidates] > 0.0)), int(accepted.sum()),
                           int(np.sum(counts[candidates[accepted]])))
    return _rescale_cells(candidates[touched], accepted[touched], (u[0][touched], u[1][touched]), flat, counts,
                          cell_mass, velocities, masses, collision, seed, collision_index, DOMAIN_COLLISION, kT, stats)


def _rescale_cells(colliding, rotates, axis_uniforms, flat, counts, cell_mass, velocities, masses, collision, seed,
                   step, domain, kT, stats):
    """New velocities: the cells ``colliding`` have their relative velocities rotated (where
    ``rotates``; None: none) and, with a thermostat, rescaled to a Gamma-drawn kinetic energy."""
    new_velocities = np.array(velocities, dtype=float, copy=True)
    if colliding.size == 0:
        return new_velocities, stats
    n_cells = counts.size

    # Map each particle to its row in the list of touched cells (-1: not touched).
    row_of_cell = np.full(n_cells, -1, dtype=np.int64)
    row_of_cell[colliding] = np.arange(colliding.size)
    particle_row = row_of_cell[flat]
    members = np.nonzero(particle_row >= 0)[0]
    rows = particle_row[members]

    member_masses = masses[members]
    momentum = np.stack([np.bincount(rows, weights=member_masses * velocities[members, k], minlength=colliding.size)
                         for k in range(3)], axis=1)
    cm_velocity = momentum / cell_mass[colliding][:, None]
    relative = velocities[members] - cm_velocity[rows]
    if rotates is None:
        pass  # a thermostat pass: no rotation
    elif rotates.all():
        axes = random_axes(*axis_uniforms)
        relative = rotate(relative, axes[rows], collision.rotation_angle)
    else:
        rotating = rotates[rows]
        axes = random_axes(axis_uniforms[0][rotates], axis_uniforms[1][rotates])
        row_in_rotating = np.cumsum(rotates) - 1
        relative[rotating] = rotate(relative[rotating], axes[row_in_rotating[rows[rotating]]], collision.rotation_angle)

    if collision.thermostat is not None:
        if kT is None:
            raise ValueError("kT: required when the collision has a thermostat")
        kinetic = 0.5 * np.bincount(rows, weights=member_masses * np.sum(relative**2, axis=1), minlength=colliding.size)
        shape = 1.5 * (counts[colliding] - 1)
        target = kT * gamma_variates(seed, colliding.astype(np.uint64), step, domain, shape)
        scale = np.ones(colliding.size)
        positive = kinetic > 0.0
        scale[positive] = np.sqrt(target[positive] / kinetic[positive])
        relative *= scale[rows][:, None]

    new_velocities[members] = cm_velocity[rows] + relative
    return new_velocities, stats
