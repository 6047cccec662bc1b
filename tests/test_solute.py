"""A solute the user brings (openmm_mpc.solute), reference backend: its own forces unchanged, w ≡ 1,
the solute–solvent pairs against a brute-force sum, the overlap rule, momentum, the guard, TOML, errors."""

import importlib.util
import os

import numpy as np
import openmm
import pytest
from openmm import unit

import openmm_mpc
from lj_reference import solute_solvent_pair_sum
from openmm_mpc import Scene, Solute, SphereGeometry, solvate
from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.run.guard import StabilityGuard
from solute_helpers import EPSILON, SIGMA, polymer, sphere_scene

KJ, NM = unit.kilojoule_per_mole, unit.nanometer
SOLUTE_GROUP = 5  # the solute's own forces, so that their energy can be read apart from the model's


def grouped_polymer(**options):
    system, topology, positions = polymer(**options)
    for force in system.getForces():
        force.setForceGroup(SOLUTE_GROUP)
    return system, topology, positions


def energy_forces(context, groups=-1):
    state = context.getState(getEnergy=True, getForces=True, groups=groups)
    return state.getPotentialEnergy().value_in_unit(KJ), state.getForces(asNumpy=True).value_in_unit(KJ / NM)


def own_context(system, positions):
    return openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))


BACKENDS = ["reference"] + (["native"] if openmm_mpc.backends.native_available() else [])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("nonbonded", ["wca", "nonbonded", "cutoff", "periodic", "pme"])
def test_the_solutes_own_energy_and_forces_are_those_of_its_own_system(nonbonded, backend):
    charges = [0.3, -0.3, 0.2, -0.2, 0.1, -0.1]
    system, topology, positions = grouped_polymer(nonbonded=nonbonded, charges=charges)
    model = solvate(system, topology, positions, scene=sphere_scene(backend), sigma=SIGMA, epsilon=EPSILON)
    simulation = model.create_simulation(platform="Reference")
    merged_energy, merged_forces = energy_forces(simulation.context, {SOLUTE_GROUP})
    placed = model.positions.value_in_unit(NM)[model.solute_indices]
    # The solute alone in the model's box, so that periodic methods see the same images (PME: the same grid).
    system.setDefaultPeriodicBoxVectors(*model.system.getDefaultPeriodicBoxVectors())
    context = own_context(system, placed)
    context.setPositions(placed)
    own_energy, own_forces = energy_forces(context)
    # Same terms at the same (translated) positions: equal to rounding of a sum of a few tens of terms.
    assert abs(merged_energy - own_energy) <= 1e-10 * max(1.0, abs(own_energy))
    assert np.max(np.abs(merged_forces[model.solute_indices] - own_forces)) <= 1e-9 * np.max(np.abs(own_forces))
    # ... and the solvent takes no part in them.
    assert np.max(np.abs(np.delete(merged_forces, model.solute_indices, axis=0))) == 0.0


def test_lj_parameters_are_taken_from_the_nonbonded_force_when_not_declared():
    system, topology, positions = polymer(nonbonded="nonbonded", sigma=0.3, epsilon=0.8)
    solute = Solute(system, topology, positions)
    assert np.allclose(solute.sigma, 0.3, rtol=1e-15) and np.allclose(solute.epsilon, 0.8, rtol=1e-15)


def test_solute_solvent_pairs_are_the_solvents_w_times_the_mixed_lj_of_a_brute_force_sum():
    sigma = np.array([0.30, 0.34, 0.38, 0.34, 0.42, 0.34])
    epsilon = np.array([0.5, 0.99774, 1.5, 0.99774, 0.7, 2.0])
    system, topology, positions = polymer()
    model = solvate(system, topology, positions, scene=sphere_scene(), sigma=sigma, epsilon=epsilon, follow_interval=0)
    scene = model.scene
    positions = model.positions.value_in_unit(NM).copy()
    # One solvent particle inside the capped core of bead 0 (0.25 nm < 0.8 σ_ij = 0.256 nm).
    positions[-1] = positions[0] + [0.25, 0.0, 0.0]
    simulation = model.create_simulation(platform="Reference")
    simulation.context.setPositions(positions)
    model.driver.use_scene(model.scene, simulation.context)  # w of these positions
    weights = model.weights()
    force = model.solute_lj_force
    force.setForceGroup(7)
    simulation.context.reinitialize(preserveState=True)
    energy, forces = energy_forces(simulation.context, {7})
    expected_forces, expected_energy, scale = solute_solvent_pair_sum(
        positions, weights, model.solute_indices, sigma, epsilon, np.array(scene.box.lengths), scene.lennard_jones)
    solvent = np.setdiff1d(np.arange(model.n_particles), model.solute_indices)
    near = np.min(np.linalg.norm(minimum_image(positions[solvent][:, None] - positions[:6][None], 4.2), axis=2), axis=1)
    # The test covers what it claims: buffer solvent within the cutoff, and a capped pair.
    assert np.any((weights[solvent] > 0) & (weights[solvent] < 1) & (near < scene.lennard_jones.cutoff))
    assert near.min() < 0.8 * 0.5 * (sigma.min() + SIGMA)
    assert abs(energy - expected_energy) <= 1e-9 * np.sum(np.abs(scale)) / 2
    assert np.all(np.abs(forces - expected_forces) <= 1e-9 * (scale[:, None] + 1e-12))
    assert np.all(weights[model.solute_indices] == 1.0)


def test_no_solvent_overlaps_the_solute_and_the_removed_are_counted():
    system, topology, positions = polymer()
    scene = sphere_scene()
    model = solvate(system, topology, positions, scene=scene, sigma=SIGMA, epsilon=EPSILON)
    placed = model.positions.value_in_unit(NM)
    solvent = placed[len(model.solute_indices):]
    distance = np.linalg.norm(minimum_image(solvent[:, None] - placed[None, :6], np.array(scene.box.lengths)), axis=2)
    assert distance.min() >= SIGMA  # σ_ij = σ for beads of the solvent's σ
    removed = scene.n_particles - len(solvent)
    # About n × the excluded volume, 6 spheres of radius σ (overlapping): between 1 and 6 × 4/3 π σ³ n = 20.
    assert 1 <= removed <= 6 * 4 / 3 * np.pi * SIGMA**3 * scene.state.number_density
    # The centre of mass sits at the region's centre.
    com = model.masses[:6] @ placed[:6] / model.masses[:6].sum()
    assert np.allclose(com, scene.geometry.placed(scene.box.lengths).center, atol=1e-12)


def test_momentum_is_conserved_without_the_momentum_remover():
    system, topology, positions = polymer()
    # No thermostat: the collision itself conserves momentum; the buffer table is zero (no external force).
    model = solvate(system, topology, positions, scene=sphere_scene(thermostat=False), sigma=SIGMA, epsilon=EPSILON)
    index = [i for i, f in enumerate(model.system.getForces()) if isinstance(f, openmm.CMMotionRemover)]
    model.system.removeForce(index[0])
    simulation = model.create_simulation(platform="Reference")
    p0 = model.masses @ model.velocities.value_in_unit(NM / unit.picosecond)
    simulation.step(120)  # four collisions, the region following the solute
    velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(
        NM / unit.picosecond)
    scale = np.sum(model.masses * np.linalg.norm(velocities, axis=1))  # Σ |p_i|, amu nm/ps
    # Pair forces are equal and opposite and SRD conserves momentum: only rounding of the sums remains
    # (measured 9e-15 of the scale). One pair force of 1 kJ/(mol nm) without its reaction would give
    # 1.2 amu nm/ps over these 1.2 ps, 1e-4 of the scale.
    assert np.max(np.abs(model.masses @ velocities - p0)) <= 1e-12 * scale


def test_the_bonds_stay_outside_the_capped_core_and_within_fene_and_the_solute_in_the_core():
    system, topology, positions = polymer()
    model = solvate(system, topology, positions, scene=sphere_scene(), sigma=SIGMA, epsilon=EPSILON)
    simulation = model.create_simulation(platform="CPU")
    guard = StabilityGuard(model, interval=25)
    simulation.reporters.append(guard)
    lengths, reach = [], []
    for _ in range(12):
        simulation.step(25)
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(NM)[:6]
        lengths.append(np.linalg.norm(np.diff(x, axis=0), axis=1))
        geometry = model.scene.geometry
        reach.append(geometry.distance(x, model.scene.box.lengths).max())
    lengths = np.array(lengths)
    assert guard.last_good_step == 300  # the guard passed every check
    # Bonds neither compressed into the solvent's capped-core distance (0.8 σ) nor beyond FENE's R0 = 1.5 σ.
    assert lengths.min() > 0.8 * SIGMA and lengths.max() < 1.5 * SIGMA
    assert max(reach) < model.scene.geometry.inner_distance


def test_the_scene_with_a_solute_round_trips_through_toml(tmp_path):
    system, topology, positions = polymer()
    solute = Solute(system, topology, positions, sigma=SIGMA, epsilon=EPSILON).write(
        tmp_path / "polymer.xml", tmp_path / "polymer.pdb")
    scene = sphere_scene().replace(solute=solute, region_change=openmm_mpc.FollowAtoms(atoms=range(6), interval=5))
    path = tmp_path / "scene.toml"
    scene.to_toml(path)
    again = Scene.from_toml(path)
    assert again == scene and again.region_change.interval == 5 and again.solute.n_particles == 6
    # The PDB holds positions to 1e-4 nm; the models place them alike.
    a, b = openmm_mpc.build_model(scene), openmm_mpc.build_model(again)
    assert np.max(np.abs(a.positions.value_in_unit(NM) - b.positions.value_in_unit(NM))) == 0.0
    assert "[solute]" in path.read_text()


def test_bad_input_gives_one_line_naming_the_parameter(tmp_path):
    system, topology, positions = polymer(nonbonded="wca")
    cases = [
        (lambda: Solute.from_files(tmp_path / "missing.xml", tmp_path / "missing.pdb"), ValueError, "system:"),
        (lambda: (tmp_path / "bad.xml").write_text("not xml") and Solute.from_files(tmp_path / "bad.xml", __file__),
         ValueError, "system:"),
        (lambda: Solute(system, topology, positions), ValueError, "sigma:"),
        (lambda: Solute(system, topology, positions[:3], sigma=SIGMA, epsilon=EPSILON), ValueError, "positions:"),
        (lambda: Solute(openmm.System(), topology, positions), ValueError, "system:"),
        (lambda: solvate(system, topology, positions * 4, scene=sphere_scene(), sigma=SIGMA, epsilon=EPSILON),
         ValueError, "geometry:"),
        (lambda: solvate(system, topology, positions, scene=sphere_scene(), sigma=[SIGMA] * 2, epsilon=EPSILON),
         ValueError, "sigma:"),
        (lambda: solvate(system, topology, positions, scene=sphere_scene(), sigma=SIGMA, epsilon=EPSILON,
                         follow_interval=-1), ValueError, "follow_interval:"),
        (lambda: solvate(system, topology, positions, sigma=SIGMA, epsilon=EPSILON, scene=sphere_scene().replace(
            region_change=openmm_mpc.FollowAtoms(atoms=[0]))), ValueError, "follow_interval:"),
        (lambda: Solute(system, "topology", positions), TypeError, "topology:"),
    ]
    barostat = polymer(nonbonded="wca")[0]
    barostat.addForce(openmm.MonteCarloBarostat(1.0, 150.0))
    cases.append((lambda: Solute(barostat, topology, positions, sigma=SIGMA, epsilon=EPSILON), TypeError, "system:"))
    for make, error, start in cases:
        with pytest.raises(error) as caught:
            make()
        message = str(caught.value)
        assert message.startswith(start) and "\n" not in message, message


EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples")


def test_the_shipped_toml_runs_on_both_backends_with_equal_forces():
    shipped = Scene.from_toml(os.path.join(EXAMPLES, "polymer_in_sphere.toml"))
    assert shipped.solute.n_particles == 10 and isinstance(shipped.geometry, SphereGeometry)
    following = shipped.region_change
    assert following.remove_buffer_net_force and following.motion_correction_time > 0
    # The net push's removal and the motion correction are the native backend's: the reference backend
    # refuses them, so the backends are compared on the same region following without them.
    with pytest.raises(ValueError, match="remove_buffer_net_force: needs the native backend"):
        openmm_mpc.build_model(shipped.replace(backend="reference", platform="Reference"))
    scene = shipped.replace(region_change=openmm_mpc.FollowAtoms(following.atoms, following.interval))
    runs = [("reference", scene), ("native", scene), ("native", shipped)] if openmm_mpc.backends.native_available() \
        else [("reference", scene)]
    states = []
    for backend, scene in runs:
        model = openmm_mpc.build_model(scene.replace(backend=backend, platform="Reference"))
        simulation = model.create_simulation()
        states.append(energy_forces(simulation.context))
        simulation.step(10)
        assert np.all(model.current_weights(simulation.context.getState(getPositions=True).getPositions(
            asNumpy=True).value_in_unit(NM))[model.solute_indices] == 1.0)
    if len(states) == 3:  # the same System on the two backends: equal to rounding
        (e_ref, f_ref), (e_nat, f_nat), _ = states
        assert abs(e_ref - e_nat) <= 1e-9 * abs(e_ref)
        assert np.max(np.abs(f_ref - f_nat)) <= 1e-9 * np.max(np.abs(f_ref))


def test_the_example_writes_the_shipped_toml_and_runs(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("polymer_in_sphere", os.path.join(EXAMPLES, "polymer_in_sphere.py"))
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    example.main(["--steps", "500", "--write-toml", str(tmp_path)])
    written = Scene.from_toml(tmp_path / "polymer_in_sphere.toml")
    shipped = Scene.from_toml(os.path.join(EXAMPLES, "polymer_in_sphere.toml"))
    assert written.to_dict().keys() == shipped.to_dict().keys()
    # The same scene but for the steps asked for here and the files' paths.
    assert written.replace(steps=shipped.run.steps, solute=None) == shipped.replace(solute=None)
    assert np.allclose(written.solute.positions, shipped.solute.positions, atol=1e-3)  # PDB precision
    line = [line for line in capsys.readouterr().out.splitlines() if line.startswith("step 500")][0]
    radius_of_gyration = float(line.split("R_g = ")[1].split()[0])
    assert 0.2 < radius_of_gyration < 1.0  # 10 beads of 0.33 nm bonds: between a globule and a straight rod


def test_another_scenes_sphere_brings_its_table_reach_and_thermostat_but_not_another_collision_rule(tmp_path):
    spec = importlib.util.spec_from_file_location("polymer_in_sphere", os.path.join(EXAMPLES, "polymer_in_sphere.py"))
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    scene = example.polymer_scene(1)
    passes = scene.collision.thermostat.passes_between_collisions + 3  # not the example's
    thermostat = scene.collision.thermostat.replace(passes_between_collisions=passes)
    # the example's table ends at its own shell's edge (3.0 nm), so the other sphere (2.0 nm and 0.7) has none
    other = scene.replace(collision=scene.collision.replace(thermostat=thermostat), buffer_core_reach=0.1,
                          geometry=scene.geometry.replace(atomistic_radius=2.0), buffer_force_table=None)
    other.to_toml(tmp_path / "other.toml")
    taken = example.with_sphere_of(scene, str(tmp_path / "other.toml"))
    assert taken.collision.thermostat.passes_between_collisions == passes
    assert taken.geometry.atomistic_radius == 2.0 and taken.buffer_core_reach == 0.1
    assert taken.replace(collision=scene.collision, geometry=scene.geometry, buffer_core_reach=scene.buffer_core_reach,
                         buffer_force_table=scene.buffer_force_table) == scene  # nothing else taken
    rotated = other.replace(collision=other.collision.replace(rotation_angle=90.0 * unit.degree))
    rotated.to_toml(tmp_path / "rotated.toml")
    with pytest.raises(ValueError, match="collision rule"):
        example.with_sphere_of(scene, str(tmp_path / "rotated.toml"))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_slab_follows_the_solutes_x_and_a_fully_atomistic_box_takes_a_solute(backend):
    system, topology, positions = polymer()
    model = solvate(system, topology, positions, scene=sphere_scene(backend).replace(
        geometry=openmm_mpc.SlabGeometry(1.4, 0.7)), sigma=SIGMA, epsilon=EPSILON, follow_interval=5)
    simulation = model.create_simulation(platform="CPU")
    simulation.step(60)
    x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(NM)
    com_x = model.masses[:6] @ x[:6, 0] / model.masses[:6].sum()
    # Moved at step 60 onto the centre of mass (a slab's centre is an x), to rounding of the wrap into the box.
    assert abs(model.scene.geometry.center - np.mod(com_x, 4.2)) < 1e-12
    assert np.all(model.current_weights(x)[:6] == 1.0)
    # A slab as wide as the box: every particle atomistic, no MPC, the solute in it all the same.
    wide = solvate(system, topology, positions, scene=sphere_scene(backend).replace(
        geometry=openmm_mpc.SlabGeometry(4.2, 0.0)), sigma=SIGMA, epsilon=EPSILON)
    assert wide.scene.fully_atomistic and wide.collision_force is None
    simulation = wide.create_simulation(platform="CPU")
    energy_before = energy_forces(simulation.context)[0]
    simulation.step(20)
    assert np.isfinite(energy_forces(simulation.context)[0]) and energy_before < 0  # a bound LJ liquid


def test_the_profiles_count_the_solvent_only():
    system, topology, positions = polymer()
    model = solvate(system, topology, positions, scene=sphere_scene().replace(
        geometry=openmm_mpc.SlabGeometry(1.4, 0.7)), sigma=SIGMA, epsilon=EPSILON)
    simulation = model.create_simulation(platform="CPU")
    profiles = openmm_mpc.ProfileReporter(model, report_interval=5)
    simulation.reporters.append(profiles)
    simulation.step(10)
    # A slab bins every particle along x: each sample holds exactly the solvent, not the solute's 6 beads.
    assert [int(c.sum()) for c in profiles.counts] == [model.n_particles - 6] * 2


def test_the_command_line_runs_the_shipped_solute_scene(tmp_path, capsys):
    import json

    from openmm_mpc.cli import main

    out = tmp_path / "run"
    assert main(["run", "--config", os.path.join(EXAMPLES, "polymer_in_sphere.toml"), "--steps", "40", "--out",
                 str(out), "--report-interval", "20", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    scene = Scene.from_toml(out / "scene.toml")  # the run directory's scene names the solute's files too
    model = openmm_mpc.build_model(scene)
    shipped = Scene.from_toml(os.path.join(EXAMPLES, "polymer_in_sphere.toml"))
    assert scene.solute == shipped.solute
    # the table's reach into the core (0.7 nm) is the run's too, so that a resume pushes where the run did
    assert scene.buffer_core_reach == shipped.buffer_core_reach == 0.7
    # The System's particles: the solute's 10 and the solvent left after the overlapping ones were removed.
    assert summary["n_particles"] == model.system.getNumParticles() == model.n_particles
    assert 10 < scene.n_particles + 10 - model.n_particles < 10 * 8  # removed: a few per bead
    assert f"{model.n_particles} particles, backend" in capsys.readouterr().err  # the run's line counts the System
    # Resumed from its checkpoint, with the same particles (the overlap rule is deterministic).
    assert main(["run", "--resume", str(out), "--steps", "60", "--quiet"]) == 0


def test_a_bad_solute_table_is_refused_naming_the_key(tmp_path):
    data = sphere_scene().to_dict()
    cases = [({"positions": "polymer.pdb"}, "solute.system:"),
             ({"system": "polymer.xml", "positions": "polymer.pdb", "colour": "red"}, "solute: unknown keys"),
             ({"system": "missing.xml", "positions": "missing.pdb"}, "system: no such file")]
    for table, start in cases:
        with pytest.raises(ValueError) as caught:
            Scene.from_dict({**data, "solute": table}, base_directory=str(tmp_path))
        assert str(caught.value).startswith(start) and "\n" not in str(caught.value), str(caught.value)
    # An in-memory solute names no files: its scene has no TOML form until they are written.
    system, topology, positions = polymer()
    with pytest.raises(ValueError, match="^solute: a solute built in memory"):
        sphere_scene().replace(solute=Solute(system, topology, positions, SIGMA, EPSILON)).to_toml()


def test_a_solute_force_without_cutoff_on_the_cpu_platform_of_the_reference_backend_is_one_clear_error():
    system, topology, positions = polymer(nonbonded="nonbonded")
    model = solvate(system, topology, positions, scene=sphere_scene("reference"))
    with pytest.raises(ValueError) as caught:
        model.create_simulation(platform="CPU")
    assert str(caught.value).startswith("system: the solute's nonbonded force has no cutoff")
    model.create_simulation(platform="Reference")  # where OpenMM mixes them


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_solute_never_collides(backend):
    # One bead, moved into the MPC region: no force acts on it there (the solvent's w = 0, no buffer), so
    # only a collision could change its velocity; the solvent around it collides.
    system = openmm.System()
    system.addParticle(39.948)
    topology = openmm.app.Topology()
    topology.addAtom("Ar", openmm.app.Element.getBySymbol("Ar"), topology.addResidue("AR", topology.addChain()))
    # Verlet (no streaming, whose momentum removal at collisions would shift every velocity by the drift
    # it removes), and the CMMotionRemover that comes with the buffer taken out for the same reason.
    model = solvate(system, topology, [[0.0, 0.0, 0.0]], scene=sphere_scene(backend).replace(mpc_streaming=False),
                    sigma=SIGMA, epsilon=EPSILON, follow_interval=0)
    index = [i for i, f in enumerate(model.system.getForces()) if isinstance(f, openmm.CMMotionRemover)]
    model.system.removeForce(index[0])
    simulation = model.create_simulation(platform="Reference")
    positions = model.positions.value_in_unit(NM).copy()
    positions[0] = [0.05, 0.05, 0.05]  # a corner of the box: 3.5 nm from the centre, w = 0 all around
    simulation.context.setPositions(positions)
    before = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(NM / unit.picosecond)
    simulation.step(31)  # across the collision at step 30
    after = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(NM / unit.picosecond)
    # Unchanged but for rounding (OpenMM's Verlet takes v from the position difference over the step);
    # a collision changes a velocity by about its own size.
    assert np.max(np.abs(after[0] - before[0])) <= 1e-12 * np.linalg.norm(before[0])
    solvent_near = np.linalg.norm(minimum_image(positions[1:] - positions[0], 4.2), axis=1) < 1.0
    assert np.all(np.any(after[1:][solvent_near] != before[1:][solvent_near], axis=1))  # they collided
