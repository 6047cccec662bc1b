"""System builder: particles, topology, initial positions and velocities of a scene."""

import numpy as np
import openmm
from openmm import app, unit


def build_topology(scene):
    """One argon-like atom per residue, so that mdtraj and PDB readers understand the output."""
    topology = app.Topology()
    chain = topology.addChain()
    argon = app.Element.getBySymbol("Ar")
    for _ in range(scene.n_particles):
        residue = topology.addResidue("AR", chain)
        topology.addAtom("Ar", argon, residue)
    topology.setPeriodicBoxVectors(box_vectors(scene))
    return topology


def box_vectors(scene):
    x, y, z = scene.box.lengths
    return (openmm.Vec3(x, 0, 0), openmm.Vec3(0, y, 0), openmm.Vec3(0, 0, z)) * unit.nanometer


def build_base_system(scene):
    """An OpenMM System with the particles and the periodic box, and no forces yet."""
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*box_vectors(scene))
    for _ in range(scene.n_particles):
        system.addParticle(scene.lennard_jones.mass)
    return system


def lattice_positions(scene, rng):
    """N sites drawn without replacement from a rectangular lattice at least as dense as the fluid.

    The lattice spacing along each edge is L / ceil(L / s) with s = n^(−1/3), so no two
    particles start closer than about 0.95 s (1.03 σ at ρ* = 0.8): no overlaps, no minimisation
    needed. A small jitter (2% of the spacing) breaks the lattice symmetry.
    """
    lengths = np.asarray(scene.box.lengths)
    spacing = scene.state.number_density ** (-1.0 / 3.0)
    sites_per_edge = np.ceil(lengths / spacing).astype(int)
    grid = np.stack(np.meshgrid(*[np.arange(n) for n in sites_per_edge], indexing="ij"), axis=-1).reshape(-1, 3)
    chosen = rng.choice(grid.shape[0], size=scene.n_particles, replace=False)
    site_spacing = lengths / sites_per_edge
    positions = (grid[chosen] + 0.5) * site_spacing
    positions += rng.uniform(-0.02, 0.02, positions.shape) * site_spacing
    return positions


def maxwell_boltzmann_velocities(scene, rng):
    """Velocities drawn at the scene's temperature, with the total momentum removed (nm/ps)."""
    masses = np.full(scene.n_particles, scene.lennard_jones.mass)
    velocities = rng.normal(size=(scene.n_particles, 3)) * np.sqrt(scene.kT / masses)[:, None]
    velocities -= np.sum(masses[:, None] * velocities, axis=0) / masses.sum()
    return velocities


def initial_state(scene):
    """Positions (nm) and velocities (nm/ps) as NumPy arrays, reproducible from the scene's seed."""
    rng = np.random.default_rng([scene.run.seed, 0])
    return lattice_positions(scene, rng), maxwell_boltzmann_velocities(scene, rng)
