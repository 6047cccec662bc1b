"""How a scene is run: the physics of the run (:class:`RunSettings`) and where and how fast it
executes (:class:`ExecutionSettings`, which does not change the results beyond rounding)."""

from openmm_mpc.physics.philox import require_seed
from openmm_mpc.scene.spec import NANOMETER, PICOSECOND, Part, choice, flag, integer, quantity

PLATFORMS = ("Reference", "CPU", "CUDA", "OpenCL", "HIP")
BACKENDS = ("auto", "reference", "native")
#: The native weighted LJ force's Verlet-list margin where none is given, nm.
DEFAULT_NEIGHBOR_LIST_SKIN = 0.05


class RunSettings(Part):
    """What is run: time step, length, random seed, and what is recorded.

    Examples
    --------
    >>> RunSettings(time_step=0.005, steps=1000).steps
    1000
    """

    time_step: float = quantity(PICOSECOND, 0.01, low=0.0, low_open=True, doc="MD time step")
    steps: int = integer(5000, minimum=0, doc="MD steps for ``openmm-mpc run``")
    seed: int = integer(2024, check=require_seed, doc=(
        "Random seed in [0, 2**64) for initial conditions and every stochastic process"))
    weight_refresh_interval: int = integer(1, doc=(
        "Reference backend: MD steps between refreshes of the per-particle w used by the LJ force "
        "(1 = exact every step)"))
    report_interval: int = integer(100, doc="MD steps between trajectory frames and profile samples")
    profile_bin_width: float = quantity(NANOMETER, None, low=0.0, low_open=True, optional=True,
                                        doc="Width of the bins along x for profiles; None means about σ/2")
    mpc_streaming: bool = flag(True, doc=(
        "Native backend, w from a region: integrate only the particles that can reach a force before the next "
        "collision every MD step and stream the rest once per collision (MPCStreamingIntegrator); False: "
        "VerletIntegrator for every particle and a CMMotionRemover with the buffer"))


class ExecutionSettings(Part):
    """Where and how the scene executes; none of these change the physics.

    Examples
    --------
    >>> ExecutionSettings(platform="Reference", backend="reference").threads is None
    True
    """

    platform: str = choice(PLATFORMS, "CPU", doc="OpenMM platform")
    backend: str = choice(BACKENDS, "auto", doc=(
        '"auto" (native where it is built, else reference), "reference" or "native"'))
    threads: int = integer(None, optional=True, doc="Threads of the CPU platform; None leaves it to OpenMM")
    neighbor_list_skin: float = quantity(NANOMETER, DEFAULT_NEIGHBOR_LIST_SKIN, low=0.0, doc=(
        "Native backend: the weighted LJ force's Verlet list holds pairs within cutoff + skin and is rebuilt "
        "when a particle has moved skin/2; a speed knob only, the forces do not depend on it"))


RUN_FIELDS = tuple(RunSettings.__dataclass_fields__)
EXECUTION_FIELDS = tuple(ExecutionSettings.__dataclass_fields__)
assert not set(RUN_FIELDS) & set(EXECUTION_FIELDS), "Scene.replace takes both by keyword: names must differ"
