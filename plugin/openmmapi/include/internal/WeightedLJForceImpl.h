#ifndef OPENMM_MPC_WEIGHTED_LJ_FORCE_IMPL_H_
#define OPENMM_MPC_WEIGHTED_LJ_FORCE_IMPL_H_

#include "WeightedLJForce.h"
#include "SoluteLJKernel.h"
#include "WeightedLJKernel.h"
#include "internal/RegionWeight.h"
#include "internal/SubsetForceImpl.h"
#include "openmm/internal/CustomCPPForceImpl.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {

/** Weights from the region (at every evaluation) or the force's per-particle values, then the CPU kernel. */
class WeightedLJForceImpl : public OpenMM::CustomCPPForceImpl, public SubsetForceImpl {
public:
    explicit WeightedLJForceImpl(const WeightedLJForce& owner) : CustomCPPForceImpl(owner), owner(owner) {}
    const WeightedLJForce& getOwner() const { return owner; }
    void initialize(OpenMM::ContextImpl& context);
    double computeForce(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                        std::vector<OpenMM::Vec3>& forces);
    void updateParametersInContext(OpenMM::ContextImpl& context) {
        copyParameters();
        copySolute();
    }
    const std::vector<double>& getVirial() const { return virial; }
    /** Whether forces act only where the region's w > 0 (not with per-particle w, nor with a solute,
     *  whose pairs computeOnSubset leaves out): the streaming integrator's condition. */
    bool actsInRegionOnly() const { return fromGeometry && owner.getSoluteIndices().empty(); }
    RegionGeometry actingRegion() const { return geometry; }
    /** The pair force among the given particles (w from the region); rebuilds the list when the subset changed. */
    void computeOnSubset(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                         std::vector<OpenMM::Vec3>& forces, bool subsetChanged);
private:
    void copyParameters();
    void copySolute();
    void checkBox(OpenMM::ContextImpl& context, double box[3]) const;
    const WeightedLJForce& owner;
    int numParticles = 0;
    bool fromGeometry = true; ///< w from the region at each evaluation, else per particle
    RegionGeometry geometry;
    std::vector<double> weights, virial, subsetWeights;
    std::unique_ptr<WeightedLJKernel> kernel, subsetKernel; ///< all particles; the streaming integrator's subset
    // The solute (WeightedLJForce::setSoluteParticles): its pairs with the solvent, its flag per particle.
    std::unique_ptr<SoluteLJKernel> soluteKernel;
    std::vector<char> isSolute;
};

} // namespace OpenMMMPC

#endif
