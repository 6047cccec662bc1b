"""A bead-spring polymer solvated in an atomistic sphere that follows it, in a coupled LJ–MPC box.

    python examples/polymer_in_sphere.py                   # 2,000 steps (20 ps), about 5 s on 2 cores
    python examples/polymer_in_sphere.py --steps 20000 --write-toml my_dir

The polymer is built here as a plain OpenMM System: 10 argon-like beads joined by FENE bonds
(K = 30 ε/σ², R0 = 1.5 σ) with a purely repulsive WCA potential between all beads (the
Kremer–Grest model). ``openmm_mpc.solvate`` puts it at the centre of a sphere of atomistic LJ
solvent (radius 2.3 nm, a 0.7 nm buffer), removes the solvent that overlaps it, and keeps the
polymer atomistic (w = 1) wherever it goes; the sphere's centre follows the polymer's centre of
mass every 50 steps (0.5 ps), and the MPC fluid fills the rest of the 7.0 nm box (two thirds of
it). A 10-bead centre of mass drifts far less than a bead in 50 steps, and each move costs about a
millisecond (a full State and a fresh streaming selection), so following every 50 rather than every
10 steps saves about 0.05 ms a step; the lag each interval gives is measured in
docs/validation.md §9 and the cost in §11. The buffer force moves with the sphere; its net push is
removed and its motion correction (``FollowAtoms(motion_correction_time=...,
motion_correction_shape="switching")``, calibrated for this shell and table) keeps it from dragging the
core's solvent along, which would make the polymer diffuse too fast (§11). The buffer force reaches
0.7 nm into the core (``Scene(buffer_core_reach=...)``), which keeps the density flat at the core's
edge as well as in the core (§11, §11f). All of this needs the native backend.

The sizes: in this good solvent the chain swells to R_g ≈ 0.5 to 0.8 nm, its farthest bead up to
1.42 nm from the sphere's centre in 2 ns; with the LJ cutoff (0.85 nm) on top, every solvent particle
a bead interacts with is atomistic (1.42 + 0.85 < 2.3 nm). In a 2.0 nm sphere the solvent beyond
the core's edge reached that way made the polymer 6% smaller than in a fully atomistic box; in this
one its size and diffusion agree with the atomistic box (docs/validation.md §11). A solute must fit
with room for its cutoff, not just fit.

What the output looks like: a StateDataReporter line every 500 steps (temperature near 150 K),
then one line per 500 steps with the polymer's radius of gyration (about 0.5 to 0.8 nm for 10
beads), its farthest bead from the sphere's centre (well inside the 2.3 nm core) and how far the
centre is from the polymer's centre of mass (0: the line is printed at a step the centre moved).

``--write-toml DIR`` writes the polymer (``polymer.xml``, ``polymer.pdb``) and a scene file
``polymer_in_sphere.toml`` naming them in DIR; ``openmm-mpc run --config DIR/polymer_in_sphere.toml``
runs the same thing from the command line (examples/polymer_in_sphere.toml is such a file).
"""

import argparse
import os
import sys

import numpy as np
import openmm
import openmm.app as app
from openmm import unit

import openmm_mpc

SIGMA = 0.34 * unit.nanometer  # the beads are the solvent's argon: σ, ε, m
EPSILON = 0.99774 * unit.kilojoule_per_mole
MASS = 39.948 * unit.amu


def bead_spring_polymer(n_beads=10):
    """(system, topology, positions): FENE bonds and WCA beads, on a helix with bonds of 0.97 σ."""
    sigma, epsilon = SIGMA.value_in_unit(unit.nanometer), EPSILON.value_in_unit(unit.kilojoule_per_mole)
    system = openmm.System()
    for _ in range(n_beads):
        system.addParticle(MASS)
    fene = openmm.CustomBondForce("-0.5*k_fene*r0^2*log(1 - (r/r0)^2)")
    fene.addGlobalParameter("k_fene", 30 * epsilon / sigma**2)
    fene.addGlobalParameter("r0", 1.5 * sigma)
    for i in range(n_beads - 1):
        fene.addBond(i, i + 1, [])
    system.addForce(fene)
    wca = openmm.CustomNonbondedForce("4*eps_wca*((sig_wca/r)^12 - (sig_wca/r)^6) + eps_wca")
    wca.addGlobalParameter("sig_wca", sigma)
    wca.addGlobalParameter("eps_wca", epsilon)
    wca.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffNonPeriodic)  # the polymer's own pairs
    wca.setCutoffDistance(2 ** (1 / 6) * sigma)
    for _ in range(n_beads):
        wca.addParticle([])
    system.addForce(wca)

    topology = app.Topology()
    residue = topology.addResidue("POL", topology.addChain())
    atoms = [topology.addAtom(f"B{i}", app.Element.getBySymbol("Ar"), residue) for i in range(n_beads)]
    for a, b in zip(atoms[:-1], atoms[1:]):
        topology.addBond(a, b)

    bond = 0.97 * sigma  # a helix of radius 0.9 bond lengths, six beads a turn: no two beads closer than a bond
    radius, turn = 0.9 * bond, np.pi / 3
    rise = np.sqrt(bond**2 - (2 * radius * np.sin(turn / 2)) ** 2)
    k = np.arange(n_beads)
    positions = np.stack([radius * np.cos(k * turn), radius * np.sin(k * turn), rise * k], axis=1)
    return system, topology, positions * unit.nanometer


#: The buffer force F(r) for this solvent and sphere: iterated by ``openmm-mpc equilibrate`` with
#: ``--atomistic-density-correction`` (the core at the nominal density), then fine-scale steps at the core's
#: edge that reach :data:`BUFFER_CORE_REACH` into the core (validation/edge_fine_step.py; docs/validation.md
#: §11), and for the 13 thermostat passes potential steps over 2.0–2.6 nm and 1.6–2.0 nm that bring the core
#: to the nominal density at rest, so that with the polymer in it the core is as dense as in the fully atomistic
#: box (§11e, §11f). Without a table the LJ sphere around the polymer holds 20% too few solvent particles, and the
#: polymer diffuses twice as fast.
BUFFER_FORCE_TABLE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "polymer_in_sphere_buffer_force.csv")
#: How far the table acts inside the core, from its edge at 2.3 nm: the reach it was made with (the fine steps
#: lie within 0.3 nm of the edge, the inner level step 0.3–0.7 nm in).
BUFFER_CORE_REACH = 0.7 * unit.nanometer


def polymer_scene(steps):
    """Argon-like solvent at ρ* = 0.8, 150 K with its SRD-formula MPC parameters
    (:meth:`~openmm_mpc.Scene.formula_matched`, for which the table was iterated) in a 7.0 nm box
    (10³ cells, 6,981 particles) with an atomistic sphere of 2.3 nm and a 0.7 nm buffer, its buffer force and
    :data:`THERMOSTAT_PASSES` passes of the buffer cells' thermostat between collisions."""
    box = openmm_mpc.PeriodicBox(7.0, 7.0, 7.0)
    matched = openmm_mpc.Scene.formula_matched()
    collision = matched.collision.replace(thermostat=matched.collision.thermostat.replace(
        passes_between_collisions=THERMOSTAT_PASSES))
    return matched.replace(
        box=box, geometry=openmm_mpc.SphereGeometry(2.3 * unit.nanometer, 0.7 * unit.nanometer), steps=steps, seed=7,
        collision=collision, buffer_force_table=BUFFER_FORCE_TABLE, buffer_core_reach=BUFFER_CORE_REACH,
        neighbor_list_skin=NEIGHBOR_LIST_SKIN)


#: The buffer cells' thermostat passes between two collisions (30 MD steps): the 0.7 nm shell makes heat
#: between thermostat events, and with the matched scene's 2 passes its atomistic core ran 3% hot at rest;
#: 13 passes hold it within 2% (docs/validation.md §11c–§11d).
THERMOSTAT_PASSES = 13


#: The LJ Verlet list's skin for this scene: wider than the default 0.05 nm, so that the list of the
#: particles that feel forces is rebuilt about a third as often, for more pairs in it (docs/validation.md §11d).
#: A speed knob only: the forces do not depend on it.
NEIGHBOR_LIST_SKIN = 0.15 * unit.nanometer


def with_sphere_of(scene, path):
    """``scene`` with the sphere, buffer-force table (and its reach into the core) and cell thermostat of the
    scene TOML at ``path``, which must have the same box, state and collision rule but for the thermostat
    (ValueError otherwise): this solvent in another region, its buffer thermostatted as that scene's."""
    other = openmm_mpc.Scene.from_toml(path)
    same_rule = other.collision.replace(thermostat=scene.collision.thermostat) == scene.collision
    if other.box != scene.box or other.state != scene.state or not same_rule:
        raise ValueError(f"{path} must have the example's box, state and collision rule (its thermostat may differ)")
    return scene.replace(geometry=other.geometry, buffer_force_table=other.buffer_force_table,
                         buffer_core_reach=other.buffer_core_reach, collision=other.collision)


#: How long the buffer force's pressure lags behind the moving region, for this shell (0.7 nm), table and
#: fluid: the τ at which a region moving at constant speed no longer drags the core's solvent along
#: (docs/validation.md §11; a wider shell needs less), with the correction's field shaped like w's slope
#: (:data:`MOTION_CORRECTION_SHAPE`). Without it the moving shell carries the core's solvent, and the polymer
#: with it, along, and the polymer diffuses faster than in a fully atomistic box.
MOTION_CORRECTION_TIME = 1.0 * unit.picosecond
MOTION_CORRECTION_SHAPE = "switching"


def following_region(n_solute, interval=50):
    """The sphere following the solute's first ``n_solute`` particles every ``interval`` steps, its buffer
    force without a net push and with the motion correction of :data:`MOTION_CORRECTION_TIME`."""
    return openmm_mpc.FollowAtoms(range(n_solute), interval, remove_buffer_net_force=True,
                                  motion_correction_time=MOTION_CORRECTION_TIME,
                                  motion_correction_shape=MOTION_CORRECTION_SHAPE)


def radius_of_gyration(x):
    return float(np.sqrt(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1))))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="MD steps of 0.01 ps (default 2000)")
    parser.add_argument("--write-toml", metavar="DIR", help="write the polymer and a scene file naming it here")
    args = parser.parse_args(argv)

    system, topology, positions = bead_spring_polymer()
    scene = polymer_scene(args.steps).replace(region_change=following_region(system.getNumParticles()))
    model = openmm_mpc.solvate(system, topology, positions, scene=scene, sigma=SIGMA, epsilon=EPSILON,
                               follow_interval=0)  # 0: the scene's region change
    if args.write_toml:
        os.makedirs(args.write_toml, exist_ok=True)
        solute = model.scene.solute.write(os.path.join(args.write_toml, "polymer.xml"),
                                          os.path.join(args.write_toml, "polymer.pdb"))
        model.scene.replace(solute=solute).to_toml(os.path.join(args.write_toml, "polymer_in_sphere.toml"))

    simulation = model.create_simulation()  # the coupling driver and the region following the polymer
    simulation.reporters.append(app.StateDataReporter(sys.stdout, 500, step=True, temperature=True, speed=True))
    polymer = model.solute_indices
    for _ in range(args.steps // 500):
        simulation.step(500)
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        x = x[polymer]
        geometry = model.scene.geometry
        center = openmm_mpc.run.region.group_center(x, model.masses[polymer], scene.box.lengths)
        lag = np.linalg.norm(openmm_mpc.physics.geometry.minimum_image(center - np.asarray(geometry.center),
                                                                        np.asarray(scene.box.lengths)))
        print(f"step {simulation.currentStep}: R_g = {radius_of_gyration(x):.3f} nm, farthest bead "
              f"{geometry.distance(x, scene.box.lengths).max():.3f} nm from the centre, centre {lag:.4f} nm "
              "from the polymer's centre of mass")


if __name__ == "__main__":
    main()
