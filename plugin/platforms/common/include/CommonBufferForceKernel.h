#ifndef OPENMM_MPC_COMMON_BUFFER_FORCE_KERNEL_H_
#define OPENMM_MPC_COMMON_BUFFER_FORCE_KERNEL_H_

// The buffer force on the device (kernels/bufferForce.cc), one work item per particle.

#include "MPCKernels.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include <vector>

namespace OpenMMMPC {

class CommonCalcBufferForceKernel : public CalcBufferForceKernel {
public:
    CommonCalcBufferForceKernel(const std::string& name, const OpenMM::Platform& platform, OpenMM::ComputeContext& cc)
        : CalcBufferForceKernel(name, platform), cc(cc) {}
    void setParameters(const std::vector<double>& table, const RegionGeometry& geometry, bool removeNetForce,
                       const MotionCorrection& correction) override;
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy) override;
    std::string describe() const override;
private:
    template <class T> void launch(bool includeForces, bool includeEnergy);
    OpenMM::ComputeContext& cc;
    bool doubleArithmetic = false;
    int intervals = 0;
    RegionGeometry geometry;
    bool removeNetForce = false;
    MotionCorrection correction;
    OpenMM::ComputeArray table, cumulative, field; ///< field: the motion correction's G
    OpenMM::ComputeArray layerSum; ///< the layer's summed fixed-point force (x, y, z) and its particle count
    OpenMM::ComputeKernel kernel, meanKernel;
    bool argsAdded = false, meanArgsAdded = false;
};

} // namespace OpenMMMPC

#endif
