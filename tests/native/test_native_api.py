"""The Python face of the native backend: parts to forces, types, serialization."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import LennardJones, MBSThermostat, SlabGeometry, SRDCollision

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

GEOMETRY = SlabGeometry(1.0, 0.5, center=2.0)


LJ = LennardJones(0.34 * unit.nanometer, 120 * unit.kelvin, 39.948)


def test_forces_are_openmm_forces():
    forces = [native.collision_force(SRDCollision(0.7, 10, 130 * unit.degree), 1, geometry=GEOMETRY),
              native.buffer_force(np.zeros(11), GEOMETRY),
              native.weighted_lj_force(LJ, 0.05, geometry=GEOMETRY)]
    system = openmm.System()
    for force in forces:
        assert isinstance(force, openmm.Force)
        system.addForce(force)
    assert system.getNumForces() == 3
    for i, force in enumerate(forces):
        assert isinstance(native.as_native(system.getForce(i)), type(force))


def test_parts_reach_the_forces_in_md_units():
    # The parts convert quantities once; the factories pass their MD-unit values on unchanged.
    collision = SRDCollision(7 * unit.angstrom, 5, 90 * unit.degree, MBSThermostat(150 * unit.kelvin, True, False, 2))
    force = native.collision_force(collision, 2**64 - 1)
    assert force.getCellSize() == pytest.approx(0.7, rel=1e-15)
    assert force.getRotationAngle() == pytest.approx(np.pi / 2, rel=1e-15)
    assert force.getSeed() == 2**64 - 1
    assert force.getThermostatEnabled() and force.getThermostatTemperature() == 150.0
    assert force.getOption("thermostat.buffer_cells") and not force.getOption("thermostat.atomistic_cells")
    assert force.getThermostatPasses() == 2
    lj = native.weighted_lj_force(LJ, 0.05, weights=[0.5, 1.0])
    assert lj.getEpsilon() == pytest.approx(0.99774, rel=1e-4)
    assert lj.getCutoff() == pytest.approx(0.85, rel=1e-15)
    assert lj.getCapDistance() == pytest.approx(0.8 * 0.34, rel=1e-15)


def test_collide_argument_checks():
    force = native.collision_force(SRDCollision(0.5, 1, 2.0), 1)
    x = np.zeros((4, 3))
    with pytest.raises(ValueError, match="^positions:"):
        native.collide(force, x[:3], x, np.ones(4), [1.0, 1.0, 1.0], 1)
    with pytest.raises(ValueError, match="^box_lengths:"):
        native.collide(force, x, x, np.ones(4), [1.0, 1.0], 1)
    with pytest.raises(ValueError, match="^collision_index:"):
        native.collide(force, x, x, np.ones(4), [1.0, 1.0, 1.0], -1)


def test_serialized_xml_names_every_parameter():
    force = native.collision_force(SRDCollision(0.7, 10, 2.0, MBSThermostat(120.0)), 2**63 + 3, weights=[0.1, 0.9])
    force.setForceGroup(3)
    xml = openmm.XmlSerializer.serialize(force)
    copy = native.as_native(openmm.XmlSerializer.deserialize(xml))
    assert (copy.getCellSize(), copy.getCollisionInterval(), copy.getRotationAngle(), copy.getSeed()) == (0.7, 10, 2.0,
                                                                                                         2**63 + 3)
    assert copy.getThermostatEnabled() and copy.getThermostatTemperature() == 120.0
    assert not copy.usesSlabGeometry() and list(copy.getParticleWeights()) == [0.1, 0.9]
    assert copy.getForceGroup() == 3
    assert openmm.XmlSerializer.serialize(copy) == xml


def test_per_particle_weights_must_match_the_system():
    force = native.collision_force(SRDCollision(0.5, 1, 2.0), 1, weights=[0.5, 0.5])
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(openmm.Vec3(2, 0, 0), openmm.Vec3(0, 2, 0), openmm.Vec3(0, 0, 2))
    for _ in range(3):
        system.addParticle(1.0)
    system.addForce(force)
    with pytest.raises(openmm.OpenMMException, match="weights"):
        openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
