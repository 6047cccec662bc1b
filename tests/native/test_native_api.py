"""The Python face of the native backend: validation before C++, types, serialization."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import SlabGeometry

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

GEOMETRY = SlabGeometry(1.0, 0.5, center=2.0)


def test_forces_are_openmm_forces():
    forces = [native.mpc_collision_force(0.7, 10, 130 * unit.degree, 1, geometry=GEOMETRY),
              native.buffer_force(np.zeros(11), GEOMETRY),
              native.weighted_lj_force(0.34 * unit.nanometer, 120 * unit.kelvin, geometry=GEOMETRY)]
    system = openmm.System()
    for force in forces:
        assert isinstance(force, openmm.Force)
        system.addForce(force)
    assert system.getNumForces() == 3
    for i, force in enumerate(forces):
        assert isinstance(native.as_native(system.getForce(i)), type(force))


def test_quantities_are_converted():
    force = native.mpc_collision_force(7 * unit.angstrom, 5, 90 * unit.degree, 2**64 - 1, temperature=150 * unit.kelvin)
    assert force.getCellSize() == pytest.approx(0.7)
    assert force.getRotationAngle() == pytest.approx(np.pi / 2)
    assert force.getSeed() == 2**64 - 1
    assert force.getThermostatEnabled() and force.getThermostatTemperature() == 150.0
    lj = native.weighted_lj_force(0.34, 120 * unit.kelvin, weights=[0.5, 1.0])
    assert lj.getEpsilon() == pytest.approx(0.99774, rel=1e-4)
    assert lj.getCutoff() == pytest.approx(0.85)


@pytest.mark.parametrize("kwargs, name", [
    (dict(cell_size=0.0), "cell_size"),
    (dict(cell_size=-1 * unit.nanometer), "cell_size"),
    (dict(collision_interval=0), "collision_interval"),
    (dict(collision_interval=2.5), "collision_interval"),
    (dict(rotation_angle=0.0), "rotation_angle"),
    (dict(rotation_angle=200 * unit.degree), "rotation_angle"),
    (dict(seed=-1), "seed"),
    (dict(seed=2**64), "seed"),
    (dict(temperature=-5.0), "temperature"),
    (dict(weights=[0.5, 1.5]), "weights"),
    (dict(geometry=SlabGeometry(1.0, 0.5)), "geometry"),
    (dict(geometry=GEOMETRY, weights=[0.5]), "weights"),
    (dict(num_threads=-1), "num_threads"),
])
def test_bad_collision_parameters_raise_value_error_naming_them(kwargs, name):
    args = dict(cell_size=0.7, collision_interval=10, rotation_angle=2.0, seed=1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name}:"):
        native.mpc_collision_force(args.pop("cell_size"), args.pop("collision_interval"), args.pop("rotation_angle"),
                                   args.pop("seed"), **args)


@pytest.mark.parametrize("kwargs, name", [
    (dict(sigma=0.0), "sigma"),
    (dict(epsilon=-1.0), "epsilon"),
    (dict(cutoff=-0.1), "cutoff"),
    (dict(skin=-0.01), "skin"),
    (dict(geometry=None), "geometry"),
])
def test_bad_lj_parameters_raise_value_error_naming_them(kwargs, name):
    args = dict(sigma=0.34, epsilon=1.0, cutoff=0.85, skin=0.05, geometry=GEOMETRY)
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name}:"):
        native.weighted_lj_force(args.pop("sigma"), args.pop("epsilon"), args.pop("cutoff"), args.pop("skin"), **args)


def test_bad_buffer_parameters():
    with pytest.raises(ValueError, match="^table:"):
        native.buffer_force([1.0], GEOMETRY)
    with pytest.raises(ValueError, match="^table:"):
        native.buffer_force([1.0, np.nan, 2.0], GEOMETRY)
    with pytest.raises(TypeError, match="^geometry:"):
        native.buffer_force([0.0, 0.0], geometry=(1.0, 2.0, 3.0))
    with pytest.raises(TypeError, match="^seed:"):
        native.mpc_collision_force(0.7, 1, 2.0, "1")
    with pytest.raises(TypeError, match="^cell_size:"):
        native.mpc_collision_force(0.7 * unit.picosecond, 1, 2.0, 1)


def test_collide_argument_checks():
    force = native.mpc_collision_force(0.5, 1, 2.0, 1)
    x = np.zeros((4, 3))
    with pytest.raises(ValueError, match="^positions:"):
        native.collide(force, x[:3], x, np.ones(4), [1.0, 1.0, 1.0], 1)
    with pytest.raises(ValueError, match="^box_lengths:"):
        native.collide(force, x, x, np.ones(4), [1.0, 1.0], 1)
    with pytest.raises(ValueError, match="^collision_index:"):
        native.collide(force, x, x, np.ones(4), [1.0, 1.0, 1.0], -1)


def test_serialized_xml_names_every_parameter():
    force = native.mpc_collision_force(0.7, 10, 2.0, 2**63 + 3, weights=[0.1, 0.9], temperature=120.0)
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
    force = native.mpc_collision_force(0.5, 1, 2.0, 1, weights=[0.5, 0.5])
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(openmm.Vec3(2, 0, 0), openmm.Vec3(0, 2, 0), openmm.Vec3(0, 0, 2))
    for _ in range(3):
        system.addParticle(1.0)
    system.addForce(force)
    with pytest.raises(openmm.OpenMMException, match="weights"):
        openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
