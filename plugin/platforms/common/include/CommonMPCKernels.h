#ifndef OPENMM_MPC_COMMON_KERNELS_H_
#define OPENMM_MPC_COMMON_KERNELS_H_

// The device kernels, written once against OpenMM's common-compute API (ComputeContext): compiled
// into each platform's kernel library (platforms/opencl, platforms/cuda), which hands them its context.

#include "MPCKernels.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * The collision on the device arrays (posq, velm) in place: no copy to the host, apart from the
 * six counters it reads back per collision (its stats and two error flags). See
 * kernels/mpcCollision.cc for the passes. Arithmetic in double wherever the device has it (also in
 * single precision, where it then rounds only the stored velocities), else in float.
 */
class CommonApplyMPCCollisionKernel : public ApplyMPCCollisionKernel {
public:
    CommonApplyMPCCollisionKernel(const std::string& name, const OpenMM::Platform& platform, OpenMM::ComputeContext& cc)
        : ApplyMPCCollisionKernel(name, platform), cc(cc) {}
    void initialize(const OpenMM::System& system, int numThreads) override;
    void setParticleWeights(const std::vector<double>& weights) override;
    void setNonCollidingParticles(const std::vector<int>& particles) override;
    CollisionStats collide(OpenMM::ContextImpl& context, const CollisionParams& params, const double box[3],
                           long long index) override;
    std::string describe() const override;
private:
    template <class T> void uploadReals(OpenMM::ComputeArray& array, const std::vector<double>& values);
    template <class T> CollisionStats run(const CollisionParams& params, const double box[3], long long index);
    OpenMM::ComputeContext& cc;
    bool doubleArithmetic = false;
    int blockSize = 0, numAtoms = 0;
    OpenMM::ComputeArray masses, weights, collides, cellOfAtom, wrapped, members, cellCount, cellStart, stats;
    OpenMM::ComputeKernel binKernel, startsKernel, scatterKernel, cellsKernel;
    bool argsAdded = false;
};

} // namespace OpenMMMPC

#endif
