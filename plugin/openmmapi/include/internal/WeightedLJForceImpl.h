#ifndef OPENMM_MPC_WEIGHTED_LJ_FORCE_IMPL_H_
#define OPENMM_MPC_WEIGHTED_LJ_FORCE_IMPL_H_

#include "WeightedLJForce.h"
#include "SoluteLJKernel.h"
#include "WeightedLJKernel.h"
#include "internal/RegionWeight.h"
#include "internal/DeviceOrHostForceImpl.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {

/**
 * Where the platform has a CalcWeightedLJForceKernel (OpenCL, CUDA: the device library loaded), the
 * force is that kernel's, on the device arrays. Elsewhere (Reference, CPU) it is host code: w from the
 * region at every evaluation or the per-particle values, then the CPU kernels (CustomCPPForceImpl).
 */
class WeightedLJForceImpl : public DeviceOrHostForceImpl {
public:
    explicit WeightedLJForceImpl(const WeightedLJForce& owner) : DeviceOrHostForceImpl(owner), owner(owner) {}
    const WeightedLJForce& getOwner() const { return owner; }
    void initialize(OpenMM::ContextImpl& context);
    double computeForce(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                        std::vector<OpenMM::Vec3>& forces);
    void updateParametersInContext(OpenMM::ContextImpl& context) {
        copyParameters();
        copySolute();
    }
    /** The last host evaluation's pair virial; throws on a device kernel (it does not compute one). */
    const std::vector<double>& getVirial() const;
    /** Which kernel computes the force, for the run's log. */
    std::string describeKernel() const;
    /** Whether forces act only where the region's w > 0 and on the solute (not with per-particle w):
     *  the streaming integrator's condition. A solute-solvent pair is weighted by the solvent's w, so
     *  outside the region only the solute feels a force. */
    bool actsInRegionOnly() const { return fromGeometry; }
    RegionGeometry actingRegion() const { return geometry; }
    std::vector<int> soluteParticles() const;
    /** The pair force among the given particles (w from the region); rebuilds the list when the subset changed. */
    void computeOnSubset(OpenMM::ContextImpl& context, const std::vector<int>& indices,
                         const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces,
                         bool subsetChanged);
private:
    void copyParameters();
    void copySolute();
    void checkBox(OpenMM::ContextImpl& context, double box[3]) const;
    const WeightedLJForce& owner;
    int numParticles = 0, numThreads = 0;
    bool fromGeometry = true; ///< w from the region at each evaluation, else per particle
    RegionGeometry geometry;
    std::vector<double> weights, virial, subsetWeights;
    std::unique_ptr<WeightedLJKernel> kernel, subsetKernel; ///< all particles; the streaming integrator's subset
    // The solute (WeightedLJForce::setSoluteParticles): its pairs with the solvent, its flag per particle.
    std::unique_ptr<SoluteLJKernel> soluteKernel, subsetSoluteKernel; ///< all particles; the integrator's subset
    std::vector<char> isSolute, subsetIsSolute;
    bool subsetSoluteStale = true; ///< the solute changed since subsetSoluteKernel was set
};

} // namespace OpenMMMPC

#endif
