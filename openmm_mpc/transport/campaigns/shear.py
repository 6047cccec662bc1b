"""Shear viscosity by periodic forcing: a steady sinusoidal shear flow driven by a body force.

Every collision interval Δt each particle's y velocity is kicked by A Δt cos(k x), k = 2π/L_x (the
cosine :class:`~openmm_mpc.scene.body_force.BodyForce`, whose kick this is). In the linear regime
the y velocity field is u(x) = U cos(k x), and between two kicks the mode
decays by a factor λ = exp(−ν k² Δt) (streaming and collisions together; this is what defines ν
at this wave vector). Measured just before a kick, the steady amplitude U obeys
U = λ (U + A Δt), so

    ν = ln(1 + A Δt / U) / (k² Δt),

exact for any ν k² Δt, with no fit and no integration window. This is the periodic-perturbation
method (Hess, J. Chem. Phys. 116, 209 (2002)) with the kick written for a fluid whose collisions
happen at discrete times; unlike a pair virial it works for the MPC fluid's collisional stress.
The MBS thermostat removes the viscous heat (it rescales velocities relative to each cell's
centre of mass, so it does not damp the flow).

The amplitude is estimated as U = 2 ⟨v_y cos(k x)⟩ over the particles (equal masses) and time;
errors are from blocks of the time series. :func:`forced_amplitude` is the inverse: the U a given ν
settles at.
"""

import dataclasses

import numpy as np
from openmm import unit

from openmm_mpc._units import BOLTZMANN, require_int, require_positive
from openmm_mpc.model import build_model
from openmm_mpc.scene.body_force import BodyForce
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.campaigns.calibration import pure_mpc_cube
from openmm_mpc.transport.estimators import Estimate, _blocked


def kinematic_viscosity_from_forced_amplitude(amplitude, acceleration, interval, wave_number):
    """ν from the steady amplitude U (measured before a kick) of a flow kicked by A Δt cos(kx) (in v_y).

    Parameters
    ----------
    amplitude : float or numpy.ndarray
        U, nm/ps (must be positive: the flow follows the force).
    acceleration : float
        A, nm/ps².
    interval : float
        Δt between kicks, ps.
    wave_number : float
        k, 1/nm.
    """
    amplitude = np.asarray(amplitude, dtype=float)
    if np.any(amplitude <= 0):
        raise ValueError("amplitude: the steady flow amplitude must be positive (along the force); got "
                         f"{amplitude.min():.3g} nm/ps: the forcing is too weak for the noise, or not in steady state")
    return np.log1p(acceleration * interval / amplitude) / (wave_number**2 * interval)


def forced_amplitude(acceleration, kinematic_viscosity, wave_number, interval):
    """The steady amplitude U, just before a kick, of a mode kicked by A τ cos(kx) every τ and decaying as e^{−ν k² t}.

    U = λ A τ / (1 − λ), λ = exp(−ν k² τ): the inverse of :func:`kinematic_viscosity_from_forced_amplitude`.
    Averaged over the time between kicks the amplitude is A / (ν k²) = A ρ L² / (4π² η) exactly,
    the steady amplitude of a continuous force; just before a kick it is lower by a factor
    ν k² τ / (e^{ν k² τ} − 1) ≈ 1 − ν k² τ / 2.

    Parameters
    ----------
    acceleration : float
        A, nm/ps² (either sign; U has its sign).
    kinematic_viscosity : float
        ν, nm²/ps (> 0).
    wave_number : float
        k, 1/nm.
    interval : float
        τ between kicks, ps (> 0).
    """
    if not kinematic_viscosity > 0 or not interval > 0:
        raise ValueError(f"kinematic_viscosity: ν and the interval must be > 0, got {kinematic_viscosity!r}, "
                         f"{interval!r}")
    decay = float(np.exp(-kinematic_viscosity * wave_number**2 * interval))
    return acceleration * interval * decay / (1.0 - decay)


@dataclasses.dataclass(frozen=True)
class ForcedShearMeasurement:
    """Result of :func:`measure_viscosity_periodic_forcing` (MD units).

    Attributes
    ----------
    kinematic_viscosity : Estimate
        ν at k = 2π/L_x, nm²/ps.
    shear_viscosity : Estimate
        η = ρ_m ν, amu/(nm ps).
    amplitude : Estimate
        Steady flow amplitude U, nm/ps.
    acceleration, wave_number, box_length, thermal_speed : float
        A (nm/ps²), k (1/nm), L (nm) and √(k_B T/m) (nm/ps).
    n_particles, collisions : int
    """

    kinematic_viscosity: Estimate
    shear_viscosity: Estimate
    amplitude: Estimate
    acceleration: float
    wave_number: float
    box_length: float
    thermal_speed: float
    n_particles: int
    collisions: int

    def to_json(self):
        return {"nu_nm2_per_ps": self.kinematic_viscosity.value, "nu_error": self.kinematic_viscosity.error,
                "eta_amu_per_nm_ps": self.shear_viscosity.value, "eta_error": self.shear_viscosity.error,
                "amplitude_nm_per_ps": self.amplitude.value, "amplitude_error": self.amplitude.error,
                "amplitude_over_thermal_speed": self.amplitude.value / self.thermal_speed,
                "acceleration_nm_per_ps2": self.acceleration, "wave_number_per_nm": self.wave_number,
                "box_length_nm": self.box_length, "n_particles": self.n_particles, "collisions": self.collisions}


def measure_viscosity_periodic_forcing(scene, collisions=4000, cells_per_edge=10, flow_fraction=0.1,
                                       expected_viscosity=None, n_blocks=5, seed=None):
    """Run ``scene``'s MPC fluid alone in a cubic box under periodic forcing and measure ν and η.

    Parameters
    ----------
    scene : Scene
        Gives the state point, the mass and the collision rule (``scene.collision``).
    collisions : int
        Sampled collisions, after a transient of 10 / (ν k² Δt) collisions. Default 4000.
    cells_per_edge : int
        Edge of the cubic box in cells; k = 2π / (cells_per_edge a). Default 10.
    flow_fraction : float
        Wanted U over the thermal speed √(k_B T/m); A is chosen from ``expected_viscosity`` to give
        it. Small enough to stay linear, large enough to stand above the noise. Default 0.1.
    expected_viscosity : float or None
        ν used only to choose A and the transient, nm²/ps; default: the SRD formula's.
    n_blocks : int
        Blocks for the error bars. Default 5.
    seed : int or None
        Collision seed; default the scene's.
    """
    collisions = require_int(collisions, "collisions")
    cells_per_edge = require_int(cells_per_edge, "cells_per_edge", minimum=3)
    flow_fraction = require_positive(flow_fraction, "flow_fraction")
    n_blocks = require_int(n_blocks, "n_blocks", minimum=2)
    length = scene.collision.cell_size * cells_per_edge
    fast = pure_mpc_cube(scene, cells_per_edge, **({"seed": seed} if seed is not None else {}))
    model = build_model(fast)
    simulation = model.create_simulation()
    context = simulation.context
    collision_time = fast.run.time_step
    wave_number = 2.0 * np.pi / length
    mass = scene.lennard_jones.mass
    thermal_speed = float(np.sqrt(BOLTZMANN * scene.state.temperature / mass))
    if expected_viscosity is None:
        expected_viscosity = srd_transport(scene.collision.cell_size, collision_time, scene.collision.rotation_angle,
                                           fast.n_particles / cells_per_edge**3, mass,
                                           scene.state.temperature).kinematic_viscosity
    decay = expected_viscosity * wave_number**2 * collision_time  # per collision
    acceleration = flow_fraction * thermal_speed * (1.0 - np.exp(-decay)) / (np.exp(-decay) * collision_time)
    transient = int(np.ceil(10.0 / decay))

    force = BodyForce(acceleration, "cosine")
    box = (length, length, length)
    amplitudes = np.empty(collisions)
    for index in range(transient + collisions):
        state = context.getState(getPositions=True, getVelocities=True)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        if index >= transient:
            amplitudes[index - transient] = 2.0 * np.mean(velocities[:, 1] * force.profile_at(positions[:, 0], length))
        context.setVelocities(force.kick(positions, velocities, box, collision_time))
        simulation.step(1)

    mass_density = model.masses.sum() / length**3

    def viscosity_of(block):
        return float(kinematic_viscosity_from_forced_amplitude(block.mean(), acceleration, collision_time, wave_number))

    return ForcedShearMeasurement(_blocked(amplitudes, n_blocks, viscosity_of),
                                  _blocked(amplitudes, n_blocks, lambda block: viscosity_of(block) * mass_density),
                                  _blocked(amplitudes, n_blocks, np.mean), float(acceleration), float(wave_number),
                                  float(length), thermal_speed, fast.n_particles, collisions)


def steady_shear_profile(x, viscosity, mass_density, acceleration, length):
    """The steady flow u_y(x) of a fluid with η(x) driven by A cos(2π x / L): what an η mismatch looks like.

    Momentum balance in steady state, d/dx (η du/dx) = −ρ A cos(kx), integrates to
    η(x) u'(x) = −(ρ A / k) sin(kx) + C; C makes u periodic (∮ u' dx = 0) and the constant of the
    second integration gives zero mean momentum (the total momentum is held at zero). For a
    uniform η it is (A ρ / (η k²)) cos(kx); where η changes, the shear rate u' jumps by the ratio
    of the viscosities while the stress η u' stays continuous: a kink in u at each step of η.

    Parameters
    ----------
    x : numpy.ndarray
        A uniform grid over one period, [0, L) (nm), fine enough to resolve η(x).
    viscosity : numpy.ndarray
        η at ``x``, amu/(nm ps) (> 0).
    mass_density : float or numpy.ndarray
        ρ (at ``x``), amu/nm³.
    acceleration : float
        A, nm/ps².
    length : float
        L, nm.

    Returns
    -------
    numpy.ndarray
        u_y at ``x``, nm/ps (continuous forcing: the mean over the time between kicks).
    """
    x, viscosity = np.asarray(x, dtype=float), np.asarray(viscosity, dtype=float)
    if x.shape != viscosity.shape or x.ndim != 1 or x.size < 8:
        raise ValueError("x: a 1-d grid of at least 8 points, of the shape of viscosity")
    if np.any(viscosity <= 0):
        raise ValueError("viscosity: must be > 0 everywhere")
    k = 2.0 * np.pi / length
    dx = length / x.size
    if not np.allclose(np.diff(x), dx, rtol=1e-9, atol=1e-12):
        raise ValueError(f"x: must be a uniform grid of spacing L / len(x) = {dx:g} nm over [0, L)")
    inverse = 1.0 / viscosity
    stress = -(np.asarray(mass_density) * acceleration / k) * np.sin(k * x)
    constant = -np.sum(stress * inverse) / np.sum(inverse)
    slope = (stress + constant) * inverse
    # Trapezoid on the periodic grid: u at each point from the slope at its left and right.
    u = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * dx)])
    weights = np.broadcast_to(np.asarray(mass_density, dtype=float), u.shape)
    return u - np.sum(weights * u) / np.sum(weights)
