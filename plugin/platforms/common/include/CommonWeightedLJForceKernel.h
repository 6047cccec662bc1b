#ifndef OPENMM_MPC_COMMON_WEIGHTED_LJ_FORCE_KERNEL_H_
#define OPENMM_MPC_COMMON_WEIGHTED_LJ_FORCE_KERNEL_H_

// The weighted LJ force on the device (kernels/weightedLJ.cc): a cell list of the w > 0 particles
// rebuilt at every evaluation, one work group per cell, one work item per listed particle in it.

#include "MPCKernels.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include <vector>

namespace OpenMMMPC {

class CommonCalcWeightedLJForceKernel : public CalcWeightedLJForceKernel {
public:
    CommonCalcWeightedLJForceKernel(const std::string& name, const OpenMM::Platform& platform, OpenMM::ComputeContext& cc)
        : CalcWeightedLJForceKernel(name, platform), cc(cc) {}
    void initialize(const OpenMM::System& system, double sigma, double epsilon, double cutoff, double capDistance) override;
    void setWeights(bool fromGeometry, const RegionGeometry& geometry, const std::vector<double>& weights) override;
    void setSolute(const std::vector<int>& indices, const std::vector<double>& sigmas,
                   const std::vector<double>& epsilons) override;
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy) override;
    std::string describe() const override;
private:
    template <class T> void upload(OpenMM::ComputeArray& array, const std::vector<double>& values);
    template <class T> void launch(bool includeForces, bool includeEnergy);
    /** The 8 constants of a pair of sigma (nm), epsilon (kJ/mol) and cap distance (nm), as the CPU kernels derive them. */
    void appendConstants(double pairSigma, double pairEpsilon, double rcap, std::vector<double>& constants) const;
    OpenMM::ComputeContext& cc;
    bool doubleArithmetic = false, fromGeometry = true;
    int numAtoms = 0, blockSize = 0;
    double sigma = 0, epsilon = 0, cutoff = 0, capDistance = 0;
    RegionGeometry geometry;
    OpenMM::ComputeArray particleWeights, pairType, pairConstants, weightOfAtom, position, cellOfAtom, members, cellCount,
        cellStart, slotData, slotType;
    OpenMM::ComputeKernel binKernel, startsKernel, scatterKernel, sortKernel, gatherKernel, forceKernel;
    bool argsAdded = false;
};

} // namespace OpenMMMPC

#endif
