#ifndef OPENMM_MPC_PYTHON_H_
#define OPENMM_MPC_PYTHON_H_

// The C++ side of the methods that openmm_mpc_native.i adds to the forces with %extend. SWIG calls a
// body-less %extend method Namespace_Class_method(self, ...), hence these names.

#include <Python.h>
#include "BufferForce.h"
#include "MPCCollisionForce.h"
#include "MPCStreamingIntegrator.h"
#include "WeightedLJForce.h"

/** openmm.OpenMMException (RuntimeError if openmm does not import): what C++ exceptions become in Python. */
PyObject* openmmMpcExceptionType();

/**
 * One collision on NumPy float64 arrays, in place: positions (N,3), velocities (N,3) overwritten,
 * masses (N,), weights (N,) or None (slab mode: ignored), box 3 lengths. Returns
 * [occupied, candidate, collided cells, collided particles]; NULL with a Python error set on failure.
 */
PyObject* OpenMMMPC_MPCCollisionForce_collideInPlace(OpenMMMPC::MPCCollisionForce* self, PyObject* positions,
                                                     PyObject* velocities, PyObject* masses, PyObject* weights,
                                                     double boxX, double boxY, double boxZ, long long collisionIndex,
                                                     int numThreads, bool thermostatPass);

// cast(force): the force as its own class (throws std::bad_cast otherwise); isinstance(force): whether it is one.
OpenMMMPC::MPCCollisionForce& OpenMMMPC_MPCCollisionForce_cast(OpenMM::Force& force);
bool OpenMMMPC_MPCCollisionForce_isinstance(OpenMM::Force& force);
OpenMMMPC::BufferForce& OpenMMMPC_BufferForce_cast(OpenMM::Force& force);
bool OpenMMMPC_BufferForce_isinstance(OpenMM::Force& force);
OpenMMMPC::WeightedLJForce& OpenMMMPC_WeightedLJForce_cast(OpenMM::Force& force);
bool OpenMMMPC_WeightedLJForce_isinstance(OpenMM::Force& force);
OpenMMMPC::MPCStreamingIntegrator& OpenMMMPC_MPCStreamingIntegrator_cast(OpenMM::Integrator& integrator);
bool OpenMMMPC_MPCStreamingIntegrator_isinstance(OpenMM::Integrator& integrator);

#endif
