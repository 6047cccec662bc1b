#ifndef OPENMM_MPC_IMPL_UTILITIES_H_
#define OPENMM_MPC_IMPL_UTILITIES_H_

// What the three force implementations ask of a Context in the same way.

#include "WeightSource.h"
#include "internal/RegionWeight.h"
#include "openmm/internal/ContextImpl.h"
#include <vector>

namespace OpenMMMPC {

/** The requested thread count; 0: the CPU platform's Threads property, else all cores. */
int resolveThreads(OpenMM::ContextImpl& context, int requested);

/** The edge lengths of the Context's box; throws (naming ``who``) if the box is not rectangular. */
void orthorhombicBox(OpenMM::ContextImpl& context, double box[3], const char* who);

/** Throws (naming ``who``) unless there is one weight per particle. */
void checkWeights(const std::vector<double>& weights, int numParticles, const char* who);

/** The region (slab or sphere) of a force, as the kernels evaluate it. */
RegionGeometry geometryOf(const RegionSource& source);

} // namespace OpenMMMPC

#endif
