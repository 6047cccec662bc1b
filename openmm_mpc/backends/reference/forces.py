"""Stock-OpenMM forces of the reference backend: weighted LJ and the tabulated buffer force."""

import numpy as np
import openmm

from openmm_mpc.buffer.table import BufferForceTable


def lj_energy_and_force(lj, r):
    """U_LJ(r) (kJ/mol) and −dU/dr (kJ/(mol nm)) of the unshifted LJ potential."""
    s6 = (lj.sigma / r) ** 6
    return 4 * lj.epsilon * (s6 * s6 - s6), 24 * lj.epsilon * (2 * s6 * s6 - s6) / r


def weighted_lj_force(lj, weights):
    """CustomNonbondedForce with energy w₁ w₂ [U(r) − U(r_c)], per-particle parameter ``w``.

    w is a per-particle parameter, not a function of position, so the force is exactly
    w_i w_j f_ij with no ∇w term; the driver refreshes w from positions between steps.
    U is LJ above the cap distance and its linear continuation below it (constant force),
    so MPC particles that overlap when they enter the buffer are pushed apart with a bounded force.
    """
    force = openmm.CustomNonbondedForce(
        "w1*w2*(select(step(r - lj_cap), 4*lj_epsilon*(s6*s6 - s6), lj_cap_energy + lj_cap_force*(lj_cap - r))"
        " - lj_energy_shift); s6 = (lj_sigma/r)^6")
    cap_energy, cap_force = lj_energy_and_force(lj, lj.cap_distance)
    force.addGlobalParameter("lj_sigma", lj.sigma)
    force.addGlobalParameter("lj_epsilon", lj.epsilon)
    force.addGlobalParameter("lj_energy_shift", lj_energy_and_force(lj, lj.cutoff)[0])
    force.addGlobalParameter("lj_cap", lj.cap_distance)
    force.addGlobalParameter("lj_cap_energy", cap_energy)
    force.addGlobalParameter("lj_cap_force", cap_force)
    force.addPerParticleParameter("w")
    force.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    force.setUseLongRangeCorrection(False)  # a correction with many distinct w makes updates slow
    for weight in weights:
        force.addParticle([float(weight)])
    force.setName("WeightedLennardJones")
    return force


def solute_lj_force(lj, weights, solute_indices, sigma, epsilon):
    """CustomNonbondedForce of the solute–solvent LJ pairs, in one interaction group solute × solvent.

    Energy w_i w_j [U_ij(r) − U_ij(r_c)] with Lorentz–Berthelot σ_ij = (σ_i + σ_j)/2,
    ε_ij = √(ε_i ε_j) from the per-particle parameters ``sigma``, ``epsilon`` (the solute's own, the
    solvent's ``lj.sigma``, ``lj.epsilon``), w = 1 on the solute and the solvent's w refreshed by the
    driver (:class:`~openmm_mpc.backends.reference.backend.SoluteLJWeightSink`); the capped core of
    the solvent scaled to the pair, r_cap,ij = (cap_distance/σ) σ_ij. As the native
    ``WeightedLJForce.setSoluteParticles``.

    Parameters
    ----------
    lj : LennardJones
        The solvent (its σ, ε, cutoff, cap distance).
    weights : array_like
        Per-particle w (the solute's entries are set to 1).
    solute_indices : array_like of int
    sigma, epsilon : array_like
        The solute's σ (nm) and ε (kJ/mol), one per solute particle.
    """
    core = ("select(step(r - cap), 4*eps*(s6*s6 - s6), cap_energy + cap_force*(cap - r));"
            "cap_energy = 4*eps*(c6*c6 - c6); cap_force = 24*eps*(2*c6*c6 - c6)/cap; c6 = (sig/cap)^6;"
            "cap = cap_ratio*sig;") if lj.cap_distance > 0 else "4*eps*(s6*s6 - s6);"
    force = openmm.CustomNonbondedForce(
        "w1*w2*(u - shift); u = " + core + "shift = 4*eps*(k6*k6 - k6); k6 = (sig/lj_cutoff)^6; s6 = (sig/r)^6;"
        "sig = 0.5*(sigma1 + sigma2); eps = sqrt(epsilon1*epsilon2)")
    force.addGlobalParameter("lj_cutoff", lj.cutoff)
    force.addGlobalParameter("cap_ratio", lj.cap_distance / lj.sigma)
    for name in ("w", "sigma", "epsilon"):
        force.addPerParticleParameter(name)
    weights = np.asarray(weights, dtype=float)
    parameters = np.column_stack([weights, np.full(weights.size, lj.sigma), np.full(weights.size, lj.epsilon)])
    solute_indices = np.asarray(solute_indices)
    parameters[solute_indices] = np.stack([np.ones(solute_indices.size), sigma, epsilon], axis=1)
    for row in parameters.tolist():
        force.addParticle(row)
    force.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    force.setUseLongRangeCorrection(False)
    solvent = np.setdiff1d(np.arange(len(weights)), solute_indices)
    force.addInteractionGroup(solute_indices.tolist(), solvent.tolist())
    force.setName("SoluteSolventLennardJones")
    return force


def plain_lj_force(lj, n_particles):
    """Stock NonbondedForce LJ for scenes with w ≡ 1: cut (not shifted) at r_c, no dispersion correction."""
    force = openmm.NonbondedForce()
    force.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    force.setUseDispersionCorrection(False)
    for _ in range(n_particles):
        force.addParticle(0.0, lj.sigma, lj.epsilon)
    force.setName("LennardJones")
    return force


def _slab_coordinate(table):
    """F_x(x) in both layers: the energy masked to 0 < s − a/2 < b (s = |x − x_c|, minimum image), a/2 less
    the table's core reach."""
    geometry = table.geometry
    half = 0.5 * geometry.atomistic_width
    expression = (
        "inside*(phi(k) - fx(k)*d - 0.5*slope(k)*d^2);"
        "d = xw - k*bin_width; k = floor(xw/bin_width); xw = x1 - box_x*floor(x1/box_x);"
        "inside = step(s - half_width)*step(outer_edge - s)*(1 - delta(s - half_width))*(1 - delta(s - outer_edge));"
        "s = abs(dx - box_x*floor(dx/box_x + 0.5)); dx = x1 - slab_center")
    return expression, (("bin_width", table.bin_width), ("box_x", table.extent),
                        ("half_width", geometry.reached_layer(table.core_reach)[0]),
                        ("outer_edge", half + geometry.buffer_width), ("slab_center", geometry.center))


def _sphere_coordinate(table):
    """F(r) r̂ in the shell: r clamped to [R, R + b] (R less the table's core reach), so the energy is
    constant (and continuous) outside it."""
    geometry = table.geometry
    expression = (
        "phi(k) - fx(k)*d - 0.5*slope(k)*d^2;"
        "d = q - k*bin_width; k = min(floor(q/bin_width), last_node); q = min(max(r, inner_radius), outer_radius);"
        "r = sqrt(dx^2 + dy^2 + dz^2);"
        + "".join(f"d{axis} = d{axis}0 - box_{axis}*floor(d{axis}0/box_{axis} + 0.5); d{axis}0 = {axis}1 - center_{axis};"
                  for axis in "xyz"))
    return expression, (("bin_width", table.bin_width), ("last_node", table.n_bins - 1),
                        ("inner_radius", geometry.reached_layer(table.core_reach)[0]),
                        ("outer_radius", geometry.outer_radius),
                        *((f"box_{axis}", length) for axis, length in zip("xyz", table.box_lengths)),
                        *((f"center_{axis}", value) for axis, value in zip("xyz", geometry.center)))


#: The energy expression of the buffer force in each geometry's coordinate, by its ``kind``.
COORDINATE_EXPRESSIONS = {"slab": _slab_coordinate, "sphere": _sphere_coordinate}


class BufferForce(BufferForceTable):
    """Tabulated force along the geometry's coordinate, acting only on particles strictly inside
    the buffers (0 < w < 1): F_x(x) along x for a slab, F(r) along the outward normal r̂ in the
    shell of a sphere (r the minimum-image distance to its centre).

    Built as a CustomCompoundBondForce with one one-particle bond per particle (CustomExternalForce
    cannot hold tables). The table index k = floor(q/h) is a Discrete1DFunction lookup, whose
    derivative is zero, and the energy φ_k − F_k d − ½ g_k d² (d = q − k h, g_k the slope) has
    −dU/dq = F_k + g_k d: exactly the linear interpolation of the table, with a continuous
    energy U = −∫F dq inside each buffer (for the sphere, everywhere: outside the shell r is
    clamped to its edges, where U is constant).

    Parameters
    ----------
    geometry : SlabGeometry or SphereGeometry
        Placed geometry (its centre set).
    box_lengths : sequence of 3 float
        Box edge lengths, nm.
    n_particles : int
    n_bins : int or None
        Number of table intervals over the coordinate's range; default None: about 0.01 nm apart
        (1120 in the default box).
    core_reach : float
        nm into the core that the force reaches from the buffer's inner edge. Default 0.

    Examples
    --------
    >>> from openmm_mpc import SphereGeometry
    >>> box = (4.9, 4.9, 4.9)
    >>> force = BufferForce(SphereGeometry(0.7, 0.9).placed(box), box, n_particles=10)
    >>> force.set_table([0.0, 2.45], [5.0, 5.0])  # 5 kJ/(mol nm) outwards in the shell
    """

    def __init__(self, geometry, box_lengths, n_particles, n_bins=None, core_reach=0.0):
        super().__init__(geometry, box_lengths, n_bins, core_reach)
        expression, parameters = COORDINATE_EXPRESSIONS[geometry.tag[1]](self)
        self.force = openmm.CustomCompoundBondForce(1, expression)
        for name, value in parameters:
            self.force.addGlobalParameter(name, value)
        self._tables = {}
        for name in ("phi", "fx", "slope"):
            table = openmm.Discrete1DFunction(np.zeros(self.n_bins + 1))
            self._tables[name] = table
            self.force.addTabulatedFunction(name, table)
        for index in range(n_particles):
            self.force.addBond([index], [])
        self.force.setUsesPeriodicBoundaryConditions(True)
        self.force.setName("BufferForce")

    def _apply_geometry(self, geometry, context):
        # The region enters only through global parameters: set their defaults and the Context's values.
        _, parameters = COORDINATE_EXPRESSIONS[geometry.tag[1]](self)
        names = [self.force.getGlobalParameterName(i) for i in range(self.force.getNumGlobalParameters())]
        for name, value in parameters:
            self.force.setGlobalParameterDefaultValue(names.index(name), value)
            if context is not None:
                context.setParameter(name, value)

    def _apply(self, table, context):
        slope = np.append(np.diff(table) / self.bin_width, 0.0)
        # φ_k = −∫₀^{x_k} F dx of the piecewise-linear F (trapezoids are exact for it).
        phi = -np.concatenate([[0.0], np.cumsum(0.5 * (table[1:] + table[:-1]) * self.bin_width)])
        for name, values_k in (("phi", phi), ("fx", table), ("slope", slope)):
            self._tables[name].setFunctionParameters(values_k)
        if context is not None:
            self.force.updateParametersInContext(context)
