"""A cosine body force across the LJ slab of the default scene: the flow builds up as the target η says.

The default scene with its buffer-force table and ``BodyForce(A, "cosine")``: every 0.28 ps (at each
collision) every particle's v_y is kicked by A τ cos(2π x / L_x). A homogeneous fluid of viscosity η
settles at the amplitude U = A ρ L_x² / (4π² η) after a few decay times L_x² / (4π² ν) ≈ 25 ps; this
short run (100 ps) prints the amplitude 2⟨v_y cos kx⟩ every 20 ps beside the homogeneous build-up
U (1 − e^{−ν k² t}) of the target η. validation/interface_shear.py measures the steady profile.

    python examples/shear_flow.py

What the output looks like: five lines "t = 20 ps: U = 0.0xx nm/ps (homogeneous target fluid 0.0xx)"
whose two numbers agree within about ±0.01 nm/ps: two standard deviations of the amplitude's thermal
noise √(k_B T/m) √(2/N) = 0.0044 nm/ps in 3,288 particles (one run of the earlier default scene, ρ* = 0.8 and
150 K: 0.0185 against 0.0196 at 20 ps, 0.0261 against 0.0347 at 100 ps).
"""

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.transport.matching import SEED_VISCOSITY_PA_S

scene = openmm_mpc.Scene.default_with_buffer_force()
rho = scene.state.number_density * scene.lennard_jones.mass  # amu/nm^3
nu = SEED_VISCOSITY_PA_S / PASCAL_SECOND_PER_MD_VISCOSITY / rho  # nm^2/ps
k = 2 * np.pi / scene.box.x
acceleration = 0.2 * np.sqrt(scene.kT / scene.lennard_jones.mass) * nu * k**2  # for U = 0.2 thermal speeds
scene = scene.replace(body_force=openmm_mpc.BodyForce(acceleration, "cosine"))
simulation = openmm_mpc.build_model(scene).create_simulation()
for block in range(1, 6):
    simulation.step(2000)
    state = simulation.context.getState(getPositions=True, getVelocities=True)
    x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
    v_y = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)[:, 1]
    t = simulation.currentStep * scene.run.time_step
    expected = acceleration / (nu * k**2) * (1 - np.exp(-nu * k**2 * t))
    print(f"t = {t:.0f} ps: U = {2 * np.mean(v_y * np.cos(k * x)):.4f} nm/ps (homogeneous target fluid {expected:.4f})")
