#ifndef OPENMM_MPC_H_
#define OPENMM_MPC_H_

// Everything a C++ user of the openmm-mpc forces includes.

#include "BufferForce.h"
#include "MPCCollisionForce.h"
#include "WeightedLJForce.h"

#endif
