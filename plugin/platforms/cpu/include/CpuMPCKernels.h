#ifndef OPENMM_MPC_CPU_KERNELS_H_
#define OPENMM_MPC_CPU_KERNELS_H_

// The host kernels: the collision of MPCCollider on the Context's positions and velocities as
// Vec3 arrays. They are the Reference and CPU platforms' kernels, and the fallback on a platform
// for which no device kernel library is loaded (it works through ContextImpl, so on any platform).

#include "MPCCollider.h"
#include "MPCKernels.h"
#include "Parallel.h"
#include "openmm/KernelFactory.h"
#include <memory>
#include <string>
#include <vector>

namespace OpenMMMPC {

class CpuApplyMPCCollisionKernel : public ApplyMPCCollisionKernel {
public:
    CpuApplyMPCCollisionKernel(const std::string& name, const OpenMM::Platform& platform)
        : ApplyMPCCollisionKernel(name, platform) {}
    void initialize(const OpenMM::System& system, int numThreads) override;
    void setParticleWeights(const std::vector<double>& weights) override { this->weights = weights; }
    void setNonCollidingParticles(const std::vector<int>& particles) override;
    CollisionStats collide(OpenMM::ContextImpl& context, const CollisionParams& params, const double box[3],
                           long long index) override;
    std::string describe() const override;
private:
    MPCCollider collider;
    std::vector<double> masses, weights;
    std::vector<OpenMM::Vec3> positions, velocities;
    // The particles that collide (all but the non-colliding ones), and their positions, velocities,
    // masses and w gathered where some do not.
    std::vector<int> colliding;
    std::vector<double> collidingMasses, collidingWeights;
    std::vector<OpenMM::Vec3> collidingPositions, collidingVelocities;
    std::shared_ptr<Workers> pool; ///< none with one thread
    int threads = 1;
};

/** Creates the host kernels; registered with the Reference and CPU platforms by registerHostKernelFactories. */
class CpuMPCKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform,
                                         OpenMM::ContextImpl& context) const override;
};

/** Registers CpuMPCKernelFactory with the Reference and CPU platforms (those present), once per process. */
void registerHostKernelFactories();

} // namespace OpenMMMPC

#endif
