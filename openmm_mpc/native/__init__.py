import openmm
