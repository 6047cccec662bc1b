"""openmm-mpc: hybrid Lennard-Jones / Multi-Particle Collision fluids in OpenMM."""

from setuptools import find_packages, setup

OPENMM_RELEASE = "8.6.1"  # the plugin and the package are built and run against exactly this release

setup(
    name="openmm-mpc",
    version="0.1.0",
    description="Adaptive-resolution coupling of a Lennard-Jones fluid to a Multi-Particle Collision fluid in OpenMM",
    packages=find_packages(include=["openmm_mpc", "openmm_mpc.*"]),
    python_requires=">=3.11",
    install_requires=[
        f"openmm=={OPENMM_RELEASE}",
        "numpy>=1.24",
        "scipy>=1.10",
        "mdtraj>=1.10",
        "tables>=3.8",
        "matplotlib>=3.7",
        "tomli-w>=1.0",
    ],
    extras_require={"test": ["pytest>=7"]},
    entry_points={"console_scripts": ["openmm-mpc=openmm_mpc.cli:main"]},
)
