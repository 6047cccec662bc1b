#ifndef OPENMM_MPC_COLLISION_PASSES_H_
#define OPENMM_MPC_COLLISION_PASSES_H_

// Helpers shared by the passes of MPCCollider (CollisionCells.cpp, CollisionRotation.cpp,
// CollisionThermostat.cpp). With T threads, thread t owns the cells [numCells t / T, numCells (t + 1) / T)
// for every per-cell sum, and the particles [n t / T, n (t + 1) / T) for every per-particle update.

#include "Parallel.h"
#include <cstdint>
#include <vector>

namespace OpenMMMPC {

/**
 * f(i) for the particles in the thread's cells, in increasing index order, so that every per-cell sum
 * adds its particles in the order numpy.bincount does. ownerLists[chunk * T + owner] holds the
 * particles of one chunk of the index range that lie in the owner's cells (see binParticles).
 * Generic: f is inlined, no std::function call per particle.
 */
template <class F>
inline void forEachOwned(const std::vector<std::vector<int> >& ownerLists, int n, int thread, int numThreads, F&& f) {
    if (numThreads == 1) {
        for (int i = 0; i < n; i++)
            f(i);
        return;
    }
    for (int chunk = 0; chunk < numThreads; chunk++)
        for (int i : ownerLists[chunk * numThreads + thread])
            f(i);
}

/** Rodrigues rotation of r about the unit axis, written like reference/collision.py:rotate. */
inline void rotateRelative(const double r[3], const double axis[3], double cosA, double sinA, double out[3]) {
    const double along = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2];
    const double cross[3] = {axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2], axis[0] * r[1] - axis[1] * r[0]};
    const double alongFactor = (1.0 - cosA) * along;
    for (int k = 0; k < 3; k++)
        out[k] = cosA * r[k] + sinA * cross[k] + alongFactor * axis[k];
}

} // namespace OpenMMMPC

#endif
