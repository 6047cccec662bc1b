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


class BufferForce(BufferForceTable):
    """Tabulated force F(x) along x, acting only on particles strictly inside the buffers (0 < w < 1).

    Built as a CustomCompoundBondForce with one one-particle bond per particle (CustomExternalForce
    cannot hold tables). The table index k = floor(x/h) is a Discrete1DFunction lookup, whose
    derivative is zero, and the energy φ_k − F_k d − ½ g_k d² (d = x − k h, g_k the slope) has
    −dU/dx = F_k + g_k d: exactly the linear interpolation of the table, with a continuous
    energy U = −∫F dx inside each buffer.

    Parameters
    ----------
    geometry : SlabGeometry
        Placed geometry (its centre set).
    box_x : float
        Box length along x, nm.
    n_particles : int
    n_bins : int or None
        Number of table intervals over [0, box_x); default None: about 0.01 nm apart (1120 in the
        default box).
    """

    def __init__(self, geometry, box_x, n_particles, n_bins=None):
        super().__init__(geometry, box_x, n_bins)
        half = 0.5 * geometry.atomistic_width
        expression = (
            "inside*(phi(k) - fx(k)*d - 0.5*slope(k)*d^2);"
            "d = xw - k*bin_width; k = floor(xw/bin_width); xw = x1 - box_x*floor(x1/box_x);"
            "inside = step(s - half_width)*step(outer_edge - s)*(1 - delta(s - half_width))*(1 - delta(s - outer_edge));"
            "s = abs(dx - box_x*floor(dx/box_x + 0.5)); dx = x1 - slab_center")
        self.force = openmm.CustomCompoundBondForce(1, expression)
        for name, value in (("bin_width", self.bin_width), ("box_x", self.box_x), ("half_width", half),
                            ("outer_edge", half + geometry.buffer_width), ("slab_center", geometry.center)):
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

    def _apply(self, table, context):
        slope = np.append(np.diff(table) / self.bin_width, 0.0)
        # φ_k = −∫₀^{x_k} F dx of the piecewise-linear F (trapezoids are exact for it).
        phi = -np.concatenate([[0.0], np.cumsum(0.5 * (table[1:] + table[:-1]) * self.bin_width)])
        for name, values_k in (("phi", phi), ("fx", table), ("slope", slope)):
            self._tables[name].setFunctionParameters(values_k)
        if context is not None:
            self.force.updateParametersInContext(context)
