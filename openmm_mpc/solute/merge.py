"""Merging a :class:`~openmm_mpc.solute.part.Solute` with a scene's solvent: particles, topology,
initial state and the solute's own forces.

The solute comes first (particles 0 … n_solute − 1), so every force of its System keeps its particle
indices; the solvent follows. Forces over every particle are restricted to the solute so that the
solvent neither changes them nor costs anything in them where OpenMM allows it:

- CustomNonbondedForce: the solvent is added with all-zero parameters and left out of the force's
  interaction groups (a group solute × solute is added where it had none), so no solvent pair is
  ever evaluated; a CutoffNonPeriodic one (no switching) becomes NoCutoff with its cutoff in the
  expression, the same energy without a neighbour list over the whole box (native backend; the
  reference backend's LJ is a stock cut-off force, which OpenMM's CPU platform does not mix with
  NoCutoff ones, so there it keeps its cutoff, and a NoCutoff solute force runs on the Reference
  platform only);
- NonbondedForce without periodic images (NoCutoff, CutoffNonPeriodic; no switching function or
  parameter offsets) is
  rewritten as the same energy: a CustomNonbondedForce of Coulomb (with OpenMM's reaction field where
  cut off) and Lorentz–Berthelot LJ over the group solute × solute, its exceptions excluded there and
  added as a CustomBondForce of plain Coulomb and LJ (as OpenMM computes exceptions). Zero-padding it
  instead would cost O(N²) for NoCutoff (16× the run time of the 3,600-particle example);
- NonbondedForce with periodic images (CutoffPeriodic, Ewald, PME, LJPME), a switching function or offsets:
  the solvent is added with charge 0 and ε = 0, which is exact (every solvent pair and reciprocal-space
  term is zero), but OpenMM still lists the solvent pairs within its cutoff, a cost in proportion
  to the whole box (docs/theory.md §10).

The overlap rule: a solvent particle is removed where it lies closer than σ_ij = (σ_i + σ_solvent)/2
(minimum image) to any solute particle i, the distance at which their mixed LJ potential is zero.
"""

import types

import numpy as np
import openmm
from openmm import app, unit

from openmm_mpc import builder
from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.solute.part import DROPPED_FORCES


def overlapping(solvent, solute, reach, box):
    """Whether each ``solvent`` position (m × 3, nm) lies within ``reach`` (n values, nm) of a ``solute``
    position (n × 3, nm), minimum image in the box of edges ``box``: a boolean array of m."""
    hit = np.zeros(len(solvent), dtype=bool)
    block = max(1, 2_000_000 // max(1, len(solute)))  # about 50 MB of separations per block
    for start in range(0, len(solvent), block):
        delta = minimum_image(solvent[start:start + block, None, :] - solute[None, :, :], box)
        hit[start:start + block] = np.any(np.einsum("mnk,mnk->mn", delta, delta) < reach**2, axis=1)
    return hit


def _cut_in_expression(expression, cutoff):
    """``expression`` (a pair energy in r) set to zero beyond ``cutoff`` (nm) by the expression itself.

    A CustomNonbondedForce with a cutoff lists every particle of the System in its neighbour list, even
    with interaction groups (about 2 ms a step for the 3,600-particle example); without one, OpenMM loops
    over the groups' pairs only. Without periodic images the two are the same energy.
    """
    return f"step({cutoff!r} - r)*solute_pair_energy; solute_pair_energy = {expression}"


#: 1/(4π ε0) in kJ nm/(mol e²), as OpenMM defines it (SimTKOpenMMRealType.h).
ONE_4PI_EPS0 = 1.0 / (4 * np.pi * 1e-6 * 8.8541878128e-12 / (1.602176634e-19**2 * 6.02214076e23))


def _rewritten_nonbonded(force, n_solute, n_solvent, cut_in_expressions):
    """The energy of a non-periodic NonbondedForce as a CustomNonbondedForce (solute × solute) and a
    CustomBondForce of its exceptions, with the solvent in neither."""
    cutoff = force.getNonbondedMethod() == openmm.NonbondedForce.CutoffNonPeriodic
    energy = ("one_4pi_eps0*q1*q2*(1/r + krf*r^2 - crf) + 4*eps*((sig/r)^12 - (sig/r)^6);"
              "sig = 0.5*(sigma1 + sigma2); eps = sqrt(epsilon1*epsilon2)")
    rc = force.getCutoffDistance().value_in_unit(unit.nanometer)
    cut_here = cutoff and cut_in_expressions
    pair = openmm.CustomNonbondedForce(_cut_in_expression(energy, rc) if cut_here else energy)
    pair.addGlobalParameter("one_4pi_eps0", ONE_4PI_EPS0)
    dielectric = force.getReactionFieldDielectric()
    # OpenMM's reaction field: k_rf = (ε − 1)/((2ε + 1) r_c³), c_rf = 3ε/((2ε + 1) r_c); none without a cutoff.
    pair.addGlobalParameter("krf", (dielectric - 1) / ((2 * dielectric + 1) * rc**3) if cutoff else 0.0)
    pair.addGlobalParameter("crf", 3 * dielectric / ((2 * dielectric + 1) * rc) if cutoff else 0.0)
    for name in ("q", "sigma", "epsilon"):
        pair.addPerParticleParameter(name)
    for index in range(n_solute):
        charge, sigma, epsilon = force.getParticleParameters(index)
        pair.addParticle([charge.value_in_unit(unit.elementary_charge), sigma.value_in_unit(unit.nanometer),
                          epsilon.value_in_unit(unit.kilojoule_per_mole)])
    for _ in range(n_solvent):
        pair.addParticle([0.0, 1.0, 0.0])
    pair.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffNonPeriodic if cutoff and not cut_here
                            else openmm.CustomNonbondedForce.NoCutoff)
    pair.setCutoffDistance(rc)
    pair.addInteractionGroup(range(n_solute), range(n_solute))
    exceptions = openmm.CustomBondForce("one_4pi_eps0*qq/r + 4*eps*((sig/r)^12 - (sig/r)^6)")
    exceptions.addGlobalParameter("one_4pi_eps0", ONE_4PI_EPS0)
    for name in ("qq", "sig", "eps"):
        exceptions.addPerBondParameter(name)
    for index in range(force.getNumExceptions()):
        i, j, charge_product, sigma, epsilon = force.getExceptionParameters(index)
        pair.addExclusion(i, j)
        qq = charge_product.value_in_unit(unit.elementary_charge**2)
        eps = epsilon.value_in_unit(unit.kilojoule_per_mole)
        if qq != 0.0 or eps != 0.0:
            exceptions.addBond(i, j, [qq, sigma.value_in_unit(unit.nanometer), eps])
    for new in (pair, exceptions):
        new.setForceGroup(force.getForceGroup())
        new.setName(force.getName())
    return [pair, exceptions]


def _restricted(force, n_solute, n_solvent, cut_in_expressions):
    """Copies of the solute's ``force`` over n_solute + n_solvent particles that the solvent takes no part in."""
    force = openmm.XmlSerializer.clone(force)
    if (isinstance(force, openmm.NonbondedForce) and not force.getUseSwitchingFunction()
            and force.getNumParticleParameterOffsets() == force.getNumExceptionParameterOffsets() == 0
            and force.getNonbondedMethod() in (openmm.NonbondedForce.NoCutoff, openmm.NonbondedForce.CutoffNonPeriodic)):
        return _rewritten_nonbonded(force, n_solute, n_solvent, cut_in_expressions)
    if isinstance(force, openmm.NonbondedForce):
        for _ in range(n_solvent):
            force.addParticle(0.0, 1.0, 0.0)
    elif isinstance(force, openmm.CustomNonbondedForce):
        zeros = [0.0] * force.getNumPerParticleParameters()
        for _ in range(n_solvent):
            force.addParticle(zeros)
        if force.getNumInteractionGroups() == 0:
            solute = range(n_solute)
            force.addInteractionGroup(solute, solute)
        if cut_in_expressions and force.getNonbondedMethod() == openmm.CustomNonbondedForce.CutoffNonPeriodic \
                and not force.getUseSwitchingFunction():
            force.setEnergyFunction(_cut_in_expression(force.getEnergyFunction(),
                                                       force.getCutoffDistance().value_in_unit(unit.nanometer)))
            force.setNonbondedMethod(openmm.CustomNonbondedForce.NoCutoff)
    return [force]


#: NonbondedForce methods with a reciprocal-space part, whose cost is the box's, not the solute's.
RECIPROCAL_SPACE = (openmm.NonbondedForce.Ewald, openmm.NonbondedForce.PME, openmm.NonbondedForce.LJPME)


def own_forces_system(solute, box_vectors):
    """The solute's System with the forces it keeps in the merge (its own bonded and nonbonded ones) and
    the scene's box: what the streaming integrator evaluates in a private Reference Context of the
    solute's particles alone, the same forces on the solute as the merged copies (which the integrator
    checks). None where a force has a reciprocal-space part (Ewald, PME): its grid is the whole box's, so
    it stays in the Context."""
    if any(isinstance(force, openmm.NonbondedForce) and force.getNonbondedMethod() in RECIPROCAL_SPACE
           for force in solute.system.getForces()):
        return None
    system = openmm.XmlSerializer.clone(solute.system)
    for index in reversed(range(system.getNumForces())):
        if isinstance(system.getForce(index), DROPPED_FORCES):
            system.removeForce(index)
    system.setDefaultPeriodicBoxVectors(*box_vectors)
    return system


def solute_topology(solute, n_solvent, box_vectors):
    """The solute's chains, residues, atoms and bonds, then one argon-like residue per solvent particle."""
    topology = app.Topology()
    atoms = {}
    for chain in solute.topology.chains():
        new_chain = topology.addChain(chain.id)
        for residue in chain.residues():
            new_residue = topology.addResidue(residue.name, new_chain, residue.id, residue.insertionCode)
            for atom in residue.atoms():
                atoms[atom] = topology.addAtom(atom.name, atom.element, new_residue, atom.id)
    for bond in solute.topology.bonds():
        topology.addBond(atoms[bond[0]], atoms[bond[1]], bond.type, bond.order)
    chain = topology.addChain()
    argon = app.Element.getBySymbol("Ar")
    for _ in range(n_solvent):
        topology.addAtom("Ar", argon, topology.addResidue("AR", chain))
    topology.setPeriodicBoxVectors(box_vectors)
    return topology


def compose(scene, cut_in_expressions=True):
    """The solvated solute of ``scene`` (which has one); ``cut_in_expressions``: whether a non-periodic
    cutoff may become part of an expression (False where the System holds a stock nonbonded force with
    a cutoff, as the reference backend's LJ: OpenMM's CPU platform refuses to mix forces with and
    without a cutoff). A namespace with ``positions`` (nm),
    ``velocities`` (nm/ps), ``masses`` (amu), ``topology``, ``system`` (particles and the solute's own
    forces), ``solute_indices``, ``own_forces`` (:func:`own_forces_system`) and ``n_removed`` (solvent
    particles removed for overlap)."""
    solute = scene.solute
    box = np.asarray(scene.box.lengths, dtype=float)
    solvent_positions, solvent_velocities = builder.initial_state(scene)
    solute_positions = solute.placed_positions(scene.geometry, box)
    reach = 0.5 * (solute.sigma + scene.lennard_jones.sigma)
    keep = ~overlapping(solvent_positions, solute_positions, reach, box)
    solvent_positions, solvent_velocities = solvent_positions[keep], solvent_velocities[keep]
    n_solute, n_solvent = solute.n_particles, int(keep.sum())
    masses = np.concatenate([solute.masses, np.full(n_solvent, scene.lennard_jones.mass)])
    # The solute's velocities at the scene's temperature, then the total momentum removed over all.
    rng = np.random.default_rng([scene.run.seed, 1])
    solute_velocities = rng.normal(size=(n_solute, 3)) * np.sqrt(scene.kT / solute.masses)[:, None]
    velocities = np.concatenate([solute_velocities, solvent_velocities])
    velocities -= masses @ velocities / masses.sum()

    box_vectors = builder.box_vectors(scene)
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*box_vectors)
    for mass in masses:
        system.addParticle(mass)
    for index in range(solute.system.getNumConstraints()):
        system.addConstraint(*solute.system.getConstraintParameters(index))
    for force in solute.system.getForces():
        if not isinstance(force, DROPPED_FORCES):
            for restricted in _restricted(force, n_solute, n_solvent, cut_in_expressions):
                system.addForce(restricted)
    return types.SimpleNamespace(
        positions=np.concatenate([solute_positions, solvent_positions]), velocities=velocities, masses=masses,
        topology=solute_topology(solute, n_solvent, box_vectors), system=system,
        solute_indices=np.arange(n_solute), own_forces=own_forces_system(solute, box_vectors),
        n_removed=int((~keep).sum()))
