"""ν of a pure-identity fluid by periodic forcing: what the every-step cell thermostat does to the viscosity.

The VACF-tail prediction (validation/vacf_tails.py) needs the fluid's own D and ν, and the ν that
script takes from the transverse current at k = 2π/L is poor in a large box (±25% in 14 nm). This
measures it by periodic forcing instead, in a cubic box (default 7 nm, 6,981 particles) of the
default fluid with every particle's w constant or random-walking, and with ``--thermostat-passes``
MBS passes between collisions (``buffer_cells=True``):

- the scene's :class:`openmm_mpc.BodyForce` kicks v_y by A τ cos(2π x / L) at every collision
  (τ = 0.3 ps), A chosen for an amplitude of ``--flow-fraction`` of the thermal speed at the
  guessed ``--nu-guess``;
- after ``--transient-ps`` (≥ 10 relaxation times 1/(ν k²)) the amplitude U = 2⟨v_y cos kx⟩ is
  sampled just before each kick; ν = ln(1 + A τ / U) / (k² τ)
  (:func:`~openmm_mpc.transport.campaigns.shear.kinematic_viscosity_from_forced_amplitude`), with the
  error from ``N_BLOCKS`` blocks.

    python validation/random_walk_viscosity.py --system random_walk --thermostat-passes 29 --threads 1
    (about 3 minutes per 200 ps)
"""

import json
import os
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import BodyForce, ConstantIdentity, PeriodicBox, RandomWalkIdentity, SlabGeometry
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.campaigns.shear import kinematic_viscosity_from_forced_amplitude

from _common import parser_for, prepare_outputs, replacing

SYSTEMS = {"random_walk": RandomWalkIdentity(0.1, update_interval=10), "w0.25": ConstantIdentity(0.25),
           "w0.5": ConstantIdentity(0.5), "w0.75": ConstantIdentity(0.75)}
N_BLOCKS = 10


class AmplitudeProbe:
    """Reporter at every kick step (after the model's own reporters): U = 2⟨v_y cos kx⟩ and T before the kick."""

    def __init__(self, length, interval, mass):
        self.length, self.interval, self.mass = length, interval, mass
        self.k = 2.0 * np.pi / length
        self.amplitudes, self.temperatures = [], []

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        self.amplitudes.append(2.0 * np.mean(v[:, 1] * np.cos(self.k * x)))
        # x and z only: the forced flow is along y.
        self.temperatures.append(self.mass * np.mean(v[:, 0] ** 2 + v[:, 2] ** 2) / (2 * BOLTZMANN))


def forced_scene(system, box, passes, flow_fraction, nu_guess, seed=None, threads=None):
    """The pure-identity cube with ``passes`` thermostat passes and the cosine body force; returns (scene, A)."""
    scene = openmm_mpc.Scene.formula_matched()
    thermostat = scene.collision.thermostat.replace(buffer_cells=True, passes_between_collisions=passes)
    scene = scene.replace(box=PeriodicBox(box, box, box), geometry=SlabGeometry(0.0, 0.0), identity=SYSTEMS[system],
                          collision=scene.collision.replace(thermostat=thermostat))
    if seed is not None:
        scene = scene.replace(seed=seed)
    if threads is not None:
        scene = scene.replace(execution=scene.execution.replace(threads=threads))
    k = 2.0 * np.pi / box
    acceleration = flow_fraction * np.sqrt(scene.kT / scene.lennard_jones.mass) * nu_guess * k**2
    return scene.replace(body_force=BodyForce(acceleration, "cosine")), acceleration


def measure(args):
    scene, acceleration = forced_scene(args.system, args.box, args.thermostat_passes, args.flow_fraction,
                                       args.nu_guess, args.seed, args.threads)
    interval = scene.body_force.kick_interval(scene)
    tau = interval * scene.run.time_step
    k = 2.0 * np.pi / args.box
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    simulation.step(int(round(args.transient_ps / tau)) * interval)
    probe = AmplitudeProbe(args.box, interval, scene.lennard_jones.mass)
    steps = int(round(args.sample_ps / tau)) * interval
    simulation.reporters += [probe, StepProgress(steps, f"random_walk_viscosity {args.system}")]
    wall = time.perf_counter()
    simulation.step(steps)
    wall = time.perf_counter() - wall
    amplitudes = np.array(probe.amplitudes)
    blocks = np.array_split(amplitudes, N_BLOCKS)
    block_nu = np.array([kinematic_viscosity_from_forced_amplitude(block.mean(), acceleration, tau, k)
                         for block in blocks])
    nu = float(kinematic_viscosity_from_forced_amplitude(amplitudes.mean(), acceleration, tau, k))
    return {"system": args.system, "identity": scene.identity.to_dict(), "collision": scene.collision.to_dict(),
            "box_nm": args.box, "n_particles": scene.n_particles, "seed": scene.run.seed,
            "acceleration_nm_per_ps2": float(acceleration), "kick_interval_ps": tau, "wave_number_per_nm": k,
            "transient_ps": args.transient_ps, "sampled_ps": steps * scene.run.time_step, "kicks": len(amplitudes),
            "amplitude_nm_per_ps": float(amplitudes.mean()),
            "amplitude_error": float(amplitudes.std(ddof=1) / np.sqrt(len(amplitudes))),
            "amplitude_over_thermal_speed": float(amplitudes.mean() / np.sqrt(scene.kT / scene.lennard_jones.mass)),
            "nu_nm2_per_ps": nu, "nu_error": float(block_nu.std(ddof=1) / np.sqrt(N_BLOCKS)), "n_blocks": N_BLOCKS,
            "temperature_xz_K": float(np.mean(probe.temperatures)), "wall_seconds": wall}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--system", choices=list(SYSTEMS), default="random_walk")
    parser.add_argument("--box", type=float, default=7.0, help="cubic box edge, nm (a multiple of the 0.7 nm cell)")
    parser.add_argument("--thermostat-passes", type=int, default=29)
    parser.add_argument("--flow-fraction", type=float, default=0.2, help="wanted U over sqrt(kT/m) at --nu-guess")
    parser.add_argument("--nu-guess", type=float, default=0.2, help="nm^2/ps; sets A only")
    parser.add_argument("--transient-ps", type=float, default=60.0)
    parser.add_argument("--sample-ps", type=float, default=200.0)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--threads", type=int, default=None, help="threads of the CPU platform (default: OpenMM's)")
    parser.add_argument("--out", default=None, help="JSON (default: results/random_walk_viscosity_SYSTEM_passesP.json)")
    args = parser.parse_args()
    if args.out is None:
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                f"random_walk_viscosity_{args.system}_passes{args.thermostat_passes}.json")
    prepare_outputs(args, args.out)
    result = measure(args)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
