"""A small bead-spring polymer as an OpenMM System, for the solute tests."""

import numpy as np
import openmm
from openmm import app

from conftest import make_scene
from openmm_mpc import SphereGeometry

SIGMA, EPSILON, MASS = 0.34, 0.99774, 39.948


def helix(n_beads, bond_length, turn=np.pi / 3):
    """Beads on a helix with consecutive beads ``bond_length`` apart (nm), radius 0.9 of it: no two
    beads closer than that (beads k, k + 2 are 1.56 bond lengths apart)."""
    radius = 0.9 * bond_length
    chord = 2 * radius * np.sin(turn / 2)
    rise = np.sqrt(bond_length**2 - chord**2)
    k = np.arange(n_beads)
    return np.stack([radius * np.cos(k * turn), radius * np.sin(k * turn), rise * k], axis=1)


NONBONDED_METHODS = {"nonbonded": openmm.NonbondedForce.NoCutoff, "cutoff": openmm.NonbondedForce.CutoffNonPeriodic,
                     "periodic": openmm.NonbondedForce.CutoffPeriodic, "pme": openmm.NonbondedForce.PME}


def polymer(n_beads=6, nonbonded="wca", sigma=SIGMA, epsilon=EPSILON, charges=None):
    """FENE-bonded beads (K = 30 ε/σ², R0 = 1.5 σ) with WCA beads (CustomNonbondedForce, "wca") or with a
    NonbondedForce of the beads' σ, ε (and ``charges``, e; 1-2 pairs excluded, 1-3 pairs scaled by 1/2) by
    one of :data:`NONBONDED_METHODS` (cutoff 0.8 nm, no dispersion correction).
    Returns (system, topology, positions in nm)."""
    system = openmm.System()
    for _ in range(n_beads):
        system.addParticle(MASS)
    fene = openmm.CustomBondForce("-0.5*k*r0^2*log(1 - (r/r0)^2)")
    fene.addGlobalParameter("k", 30 * epsilon / sigma**2)
    fene.addGlobalParameter("r0", 1.5 * sigma)
    for i in range(n_beads - 1):
        fene.addBond(i, i + 1, [])
    system.addForce(fene)
    if nonbonded == "wca":
        wca = openmm.CustomNonbondedForce("4*eps*((sig/r)^12 - (sig/r)^6) + eps")
        wca.addGlobalParameter("sig", sigma)
        wca.addGlobalParameter("eps", epsilon)
        wca.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffNonPeriodic)
        wca.setCutoffDistance(2 ** (1 / 6) * sigma)
        for _ in range(n_beads):
            wca.addParticle([])
        system.addForce(wca)
    else:
        force = openmm.NonbondedForce()
        force.setNonbondedMethod(NONBONDED_METHODS[nonbonded])
        force.setCutoffDistance(0.8)
        force.setUseDispersionCorrection(False)
        for i in range(n_beads):
            force.addParticle(0.0 if charges is None else charges[i], sigma, epsilon)
        force.createExceptionsFromBonds([(i, i + 1) for i in range(n_beads - 1)], 0.5, 0.5)
        system.addForce(force)
    system.addForce(openmm.CMMotionRemover())
    topology = app.Topology()
    chain = topology.addChain()
    residue = topology.addResidue("POL", chain)
    carbon = app.Element.getBySymbol("C")
    atoms = [topology.addAtom(f"B{i}", carbon, residue) for i in range(n_beads)]
    for a, b in zip(atoms[:-1], atoms[1:]):
        topology.addBond(a, b)
    return system, topology, helix(n_beads, 0.97 * sigma)


def sphere_scene(backend="reference", radius=1.0, buffer_width=0.7, **settings):
    """6 × 6 × 6 cells of 0.7 nm (about 1,500 solvent particles) with a sphere in the middle."""
    return make_scene(box=(4.2, 4.2, 4.2), backend=backend, **settings).replace(
        geometry=SphereGeometry(radius, buffer_width))
