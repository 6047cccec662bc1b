"""Shared pieces of the benchmark scripts: interleaved timing, the temperature check, argparse.

Every timed MD run of a benchmark is checked to stay at its set temperature, so that no speed
figure is taken on a diverging (or freezing) system again: ``benchmarks/native_lj.py`` once timed a
coupled box without a force cap that heated to 10^5 K within about 200 steps.

Temperature check
-----------------
The kinetic temperature is T = Σ m v² / ((3N − 3) k_B) from the velocities of the State (3N − 3:
the total momentum is zero, removed at the start and, with a buffer, every step by the model's
CMMotionRemover). It is sampled ``samples`` times inside every timed block (the ``getState`` calls
are inside the timer for every system alike; a copy of N velocities is ~0.01–0.1 ms, against
blocks of 10²–10⁴ ms). The mean of each block's samples must lie within ``BAND`` = ±5% of the set
T. Why ±5%: the default scene holds its temperature within 1.5% in every region
(docs/validation.md §3c) and a block mean of a box of N ≥ 2,000 particles fluctuates by less than
sqrt(2 / 3N) ≈ 1.8% (the instantaneous canonical spread); ±5% is about 3 times either, so an
equilibrated run does not fail by chance, while a run that diverges (the old box left it by a
factor of 10³), melts a lattice it was not equilibrated from, or loses heat leaves it. A failure
prints one line naming the system and ends the script with exit status 1.

Runs without a thermostat (plain OpenMM NonbondedForce, NVE) start from the package's lattice;
:func:`thermalize` redraws their velocities at T during the (untimed) warm-up until the lattice has
melted, after which NVE keeps T within the band.
"""

import argparse
import statistics
import sys
import time

import numpy as np
import openmm
from openmm import unit

BAND = 0.05
BOLTZMANN = unit.MOLAR_GAS_CONSTANT_R.value_in_unit(unit.kilojoule_per_mole / unit.kelvin)


class Parser(argparse.ArgumentParser):
    """argparse that reports bad input in one line (no usage block, no traceback)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return value


def run_main(main):
    """Call ``main()``; a ValueError (e.g. a box that is not a whole number of MPC cells) ends in one line."""
    try:
        main()
    except ValueError as error:
        sys.exit(f"{sys.argv[0]}: error: {error}")


class Run:
    """One timed system: something with ``step(n)`` and its Context."""

    def __init__(self, context, step):
        self.context, self.step = context, step
        system = context.getSystem()
        self.masses = np.array([system.getParticleMass(i).value_in_unit(unit.amu)
                                for i in range(system.getNumParticles())])

    @classmethod
    def of(cls, simulation_or_context):
        """From an ``app.Simulation`` (steps run its reporters, e.g. the coupling driver) or a Context."""
        if hasattr(simulation_or_context, "context"):
            return cls(simulation_or_context.context, simulation_or_context.step)
        context = simulation_or_context
        return cls(context, context.getIntegrator().step)

    def temperature(self):
        """Kinetic temperature now, K, with 3N − 3 degrees of freedom."""
        v = self.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(
            unit.nanometer / unit.picosecond)
        return float(np.sum(self.masses[:, None] * v**2) / ((3 * len(self.masses) - 3) * BOLTZMANN))

    def sampled_steps(self, steps, samples):
        """Run ``steps`` steps in ``samples`` chunks; the kinetic T after each chunk."""
        chunks = [len(part) for part in np.array_split(np.arange(steps), min(samples, steps))]
        temperatures = []
        for chunk in chunks:
            self.step(chunk)
            temperatures.append(self.temperature())
        return temperatures


def thermalize(run, temperature, rounds=10, steps=50, seed=1):
    """Untimed warm-up of a run without a thermostat: ``rounds`` × (``steps`` steps, then velocities drawn
    afresh at T with zero total momentum), and ``steps`` more."""
    rng = np.random.default_rng(seed)
    sigma = np.sqrt(BOLTZMANN * temperature / run.masses)[:, None]
    for _ in range(rounds):
        run.step(steps)
        velocities = rng.normal(size=(len(run.masses), 3)) * sigma
        velocities -= np.sum(run.masses[:, None] * velocities, axis=0) / run.masses.sum()
        run.context.setVelocities(velocities)
    run.step(steps)


class TemperatureLog:
    """Block-mean kinetic temperatures of each named system, checked against the band around T."""

    def __init__(self, temperature, band=BAND):
        self.temperature, self.band, self.blocks = float(temperature), band, {}

    def add(self, name, temperatures):
        self.blocks.setdefault(name, []).append(float(np.mean(temperatures)))

    def check(self):
        """Print the range of block means per system; exit 1 naming every system outside the band."""
        low, high = (1 - self.band) * self.temperature, (1 + self.band) * self.temperature
        failed = []
        for name, means in self.blocks.items():
            print(f"  T check {name}: block means {min(means):.1f}–{max(means):.1f} K "
                  f"(band {low:.1f}–{high:.1f} K, {len(means)} blocks)")
            if min(means) < low or max(means) > high:
                failed.append(name)
        for name in failed:
            print(f"FAILED temperature check: {name}: kinetic T left ±{100 * self.band:.0f}% of "
                  f"{self.temperature:.1f} K (block means {min(self.blocks[name]):.1f}–{max(self.blocks[name]):.1f} K)",
                  file=sys.stderr)
        if failed:
            sys.exit(1)


def interleaved_calls(functions, repeats):
    """Median wall seconds of each function (no MD), the calls interleaved as in :func:`interleaved`."""
    times = [[] for _ in functions]
    for repeat in range(repeats):
        for index, function in (reversed if repeat % 2 else list)(list(enumerate(functions))):
            start = time.perf_counter()
            function()
            times[index].append(time.perf_counter() - start)
    return [statistics.median(values) for values in times]


def interleaved(runs, steps, repeats, log, samples=4, warmup=0, reset=None):
    """Median wall seconds of a block of each run, the blocks interleaved so that all see the same load
    (every other round in reverse order, so that no run is always first after another).

    ``runs``: name -> :class:`Run`; ``steps``: an int or name -> steps per block. Each block's kinetic T
    goes to ``log`` (a :class:`TemperatureLog`) under the run's name. ``reset``: name -> a callable run
    (untimed) before each block of that run.
    """
    steps = steps if isinstance(steps, dict) else {name: steps for name in runs}
    for name, run in runs.items():
        if warmup:
            run.step(warmup)
    times = {name: [] for name in runs}
    for repeat in range(repeats):
        for name, run in (reversed if repeat % 2 else list)(list(runs.items())):
            if reset and name in reset:
                reset[name]()
            start = time.perf_counter()
            try:
                temperatures = run.sampled_steps(steps[name], samples)
            except openmm.OpenMMException as error:  # e.g. NaN coordinates: the run diverged
                sys.exit(f"FAILED: {name}: {error}")
            times[name].append(time.perf_counter() - start)
            log.add(name, temperatures)
    return {name: statistics.median(values) for name, values in times.items()}


def plain_nonbonded(scene, n_particles=None):
    """Plain OpenMM LJ written by hand: NonbondedForce on the scene's particles (or ``n_particles`` of the
    scene's LJ, e.g. a solvated System's), cutoff, no dispersion correction."""
    lj = scene.lennard_jones
    force = openmm.NonbondedForce()
    force.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    force.setUseDispersionCorrection(False)
    for _ in range(scene.n_particles if n_particles is None else n_particles):
        force.addParticle(0.0, lj.sigma, lj.epsilon)
    return force


def system_with(model, forces, clone=False):
    """A System with the particles and box of a model and the given forces (copies with ``clone``), no others."""
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*model.system.getDefaultPeriodicBoxVectors())
    for index in range(model.system.getNumParticles()):
        system.addParticle(model.system.getParticleMass(index))
    for force in forces:
        system.addForce(openmm.XmlSerializer.clone(force) if clone else force)
    return system


def context_for(model, system, threads, positions=None, velocities=None):
    """A CPU Context of ``system`` with a VerletIntegrator at the scene's time step, in the model's start state."""
    integrator = openmm.VerletIntegrator(model.scene.run.time_step * unit.picosecond)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
    context.setPositions(model.positions if positions is None else positions)
    context.setVelocities(model.velocities if velocities is None else velocities)
    return context
