"""Early detection of a run going unstable, with a message that says where and why."""

import numpy as np
import openmm
from openmm import unit

from openmm_mpc._units import BOLTZMANN, kinetic_temperature


class InstabilityError(RuntimeError):
    """The run went unstable; the message names the step, the particle, its region and a likely cause."""


class StabilityGuard:
    """A Simulation reporter that checks the state every ``interval`` steps and keeps the last good one.

    It raises :class:`InstabilityError` when a coordinate or velocity is not finite, when a particle
    moves faster than ``max_speed_factor`` thermal speeds √(k_B T/m) (a Maxwell–Boltzmann speed
    beyond 15 is a chance of ~1e-48 per particle: it means a blow-up in progress), or when the
    kinetic temperature leaves ``temperature_range`` × T. Speeds are taken relative to the
    centre-of-mass velocity, so a uniform flow through the box is not mistaken for heat; the
    temperature is taken relative to the local flow, the mean velocity of each cell of the MPC
    grid (unshifted, edge a), with 3 degrees of freedom per occupied cell removed, so that a
    non-uniform flow (a shear, a stagnant pile in front of the slab) is not mistaken for heat either.

    Parameters
    ----------
    model : CoupledModel
    interval : int
        MD steps between checks (default 100).
    max_speed_factor : float
        Default 15.
    temperature_range : (float, float)
        Allowed kinetic temperature as fractions of the scene's T (default (0.5, 2.0)).
    """

    def __init__(self, model, interval=100, max_speed_factor=15.0, temperature_range=(0.5, 2.0)):
        if interval < 1:
            raise ValueError(f"interval: must be a positive number of steps, got {interval}")
        self.model = model
        self.interval = int(interval)
        self.max_speed_factor = float(max_speed_factor)
        self.temperature_range = tuple(temperature_range)
        self.last_good_step = None
        self.last_good_state = None

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions", "velocities"]}

    def region_of(self, position):
        """'LJ region', 'buffer (w = …)' or 'MPC region' for a particle at ``position`` (3 values, nm)."""
        scene = self.model.scene
        if scene.identity.per_particle:  # w is not a function of x
            return repr(scene.identity)
        weight = float(scene.geometry.switching_weight(np.reshape(position, (1, 3)), scene.box.lengths)[0])
        return "LJ region (w = 1)" if weight == 1.0 else "MPC region (w = 0)" if weight == 0.0 else f"buffer (w = {weight:.4f})"

    def check(self, step, positions, velocities):
        """Raise InstabilityError if the arrays (nm, nm/ps) show a blow-up at ``step``."""
        scene = self.model.scene
        bad = ~np.all(np.isfinite(positions), axis=1) | ~np.all(np.isfinite(velocities), axis=1)
        if bad.any():
            particle = int(np.nonzero(bad)[0][0])
            raise InstabilityError(self._message(step, particle, positions, "non-finite position or velocity",
                                                 "the time step is too large for the forces present"))
        # Speeds and temperature in the centre-of-mass frame: a uniform flow is not heat.
        masses = self.model.masses
        velocities = velocities - masses @ velocities / masses.sum()
        thermal_speed = np.sqrt(BOLTZMANN * scene.state.temperature / masses)
        ratio = np.linalg.norm(velocities, axis=1) / thermal_speed
        if ratio.max() > self.max_speed_factor:
            particle = int(np.argmax(ratio))
            raise InstabilityError(self._message(
                step, particle, positions, f"speed {ratio[particle]:.1f} thermal speeds",
                "a strong repulsion between overlapping particles (MPC particles overlap when they enter the "
                "buffer, or the time step is too large): reduce run.time_step, raise lennard_jones.cap_distance "
                "(a lower force cap), or widen geometry.buffer_width"))
        temperature = self.local_temperature(positions, velocities)
        low, high = (fraction * scene.state.temperature for fraction in self.temperature_range)
        if not low <= temperature <= high:
            particle = int(np.argmax(ratio))
            raise InstabilityError(self._message(
                step, particle, positions, f"kinetic temperature relative to the local flow {temperature:.1f} K outside "
                f"[{low:.0f}, {high:.0f}] K (fastest particle shown)", "heating in the buffer without enough thermostatting, or a blow-up starting"))

    def local_temperature(self, positions, velocities):
        """Kinetic temperature (K) of the velocities relative to each MPC-grid cell's mean velocity.

        Σ m |v − u_cell|² / (3 k_B (N − N_occupied cells)): unbiased for a fluid at rest or in any
        flow that is uniform over a cell.
        """
        scene = self.model.scene
        masses = self.model.masses
        box = np.array(scene.box.lengths, dtype=float)
        cells = np.maximum(np.rint(box / scene.collision.cell_size).astype(np.int64), 1)
        index = np.minimum((np.mod(positions, box) / box * cells).astype(np.int64), cells - 1)
        flat = index[:, 0] + cells[0] * (index[:, 1] + cells[1] * index[:, 2])
        n_cells = int(np.prod(cells))
        cell_mass = np.bincount(flat, weights=masses, minlength=n_cells)
        momentum = np.stack([np.bincount(flat, weights=masses * velocities[:, k], minlength=n_cells)
                             for k in range(3)], axis=1)
        peculiar = velocities - (momentum / np.maximum(cell_mass, 1e-300)[:, None])[flat]
        degrees_of_freedom = 3 * (len(masses) - np.count_nonzero(cell_mass))
        if degrees_of_freedom <= 0:
            return kinetic_temperature(velocities, masses)
        return float(np.sum(masses * np.sum(peculiar**2, axis=1)) / (degrees_of_freedom * BOLTZMANN))

    def _message(self, step, particle, positions, what, cause):
        scene = self.model.scene
        finite = bool(np.all(np.isfinite(positions[particle])))
        # Where it is in the geometry's own coordinate: x for a slab, r from the centre for a sphere.
        coordinate = scene.geometry.coordinate(positions[particle:particle + 1], scene.box.lengths)[0] if finite \
            else float("nan")
        where = self.region_of(positions[particle]) if finite else "unknown region"
        kept = (f"; last good state at step {self.last_good_step} kept" if self.last_good_step is not None
                else "; no good state was recorded yet")
        return (f"unstable at step {step}: particle {particle} in the {where} at {scene.geometry.coordinate_name} = "
                f"{coordinate:.3f} nm: {what}. Likely cause: {cause}{kept}")

    def report(self, simulation, state):
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        self.check(simulation.currentStep, positions, velocities)
        self.last_good_step = simulation.currentStep
        self.last_good_state = state

    def write_last_good_state(self, path):
        """Write the last state that passed the checks as OpenMM XML; returns False if there is none."""
        if self.last_good_state is None:
            return False
        from openmm_mpc.run.output import write_atomically

        write_atomically(path, openmm.XmlSerializer.serialize(self.last_good_state))
        return True
