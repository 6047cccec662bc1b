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
    /** The region outside whose outer edge (inner + bufferWidth) the force is exactly zero, except on
     *  soluteParticles(). */
    virtual RegionGeometry actingRegion() const = 0;
    /** Particles (System indices, ascending) the force may act on wherever they are: a solute, always
     *  atomistic. The integrator keeps them in every subset. */
    virtual std::vector<int> soluteParticles() const { return {}; }
    /**
     * The force on the particles ``indices`` (a subset of the System, ascending, containing every particle
     * inside the acting region and every solute particle), whose positions are given: ``forces`` resized
     * and overwritten. ``subsetChanged``: the subset differs from the previous call's (any cached list is stale).
     */
    virtual void computeOnSubset(OpenMM::ContextImpl& context, const std::vector<int>& indices,
                                 const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces,
                                 bool subsetChanged) = 0;
    /** While suspended the force contributes nothing to the Context's own evaluations: the streaming
     *  integrator evaluates the System's other forces through the Context and this one on its subset. */
    void setSuspended(bool value) { suspended = value; }
protected:
    bool suspended = false;
};

} // namespace OpenMMMPC

#endif
