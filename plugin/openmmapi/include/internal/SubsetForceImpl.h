#ifndef OPENMM_MPC_SUBSET_FORCE_IMPL_H_
#define OPENMM_MPC_SUBSET_FORCE_IMPL_H_

// A plugin force that MPCStreamingIntegrator can evaluate on its active particles only.

#include "internal/RegionWeight.h"
#include "openmm/Vec3.h"
#include "openmm/internal/ContextImpl.h"
#include <vector>

namespace OpenMMMPC {

class SubsetForceImpl {
public:
    virtual ~SubsetForceImpl() {}
    /** Whether the force acts only inside actingRegion() (w from a region); false: it may act anywhere. */
    virtual bool actsInRegionOnly() const = 0;
    /** The region outside whose outer edge (inner + bufferWidth) the force is exactly zero. */
    virtual RegionGeometry actingRegion() const = 0;
    /**
     * The force on the particles whose positions are given (a subset of the System, in ascending index
     * order, containing every particle inside the acting region): ``forces`` resized and overwritten.
     * ``subsetChanged``: the subset differs from the previous call's (any cached list is stale).
     */
    virtual void computeOnSubset(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                                 std::vector<OpenMM::Vec3>& forces, bool subsetChanged) = 0;
};

} // namespace OpenMMMPC

#endif
