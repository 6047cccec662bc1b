#include "CpuMPCKernels.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include <mutex>

using namespace OpenMM;
using namespace OpenMMMPC;

void CpuApplyMPCCollisionKernel::initialize(const System& system, int numThreads) {
    masses.resize(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++)
        masses[i] = system.getParticleMass(i);
    threads = std::max(1, numThreads);
    pool = makeWorkers(threads);
}

CollisionStats CpuApplyMPCCollisionKernel::collide(ContextImpl& context, const CollisionParams& params,
                                                   const double box[3], long long index) {
    context.getPositions(positions);
    context.getVelocities(velocities);
    const double* w = params.useGeometry ? nullptr : weights.data();
    const CollisionStats stats = collider.collide(params, (int) masses.size(), &positions[0][0], &velocities[0][0],
                                                  masses.data(), w, box, index, pool.get());
    context.setVelocities(velocities);
    return stats;
}

std::string CpuApplyMPCCollisionKernel::describe() const {
    return "CPU collider (" + std::to_string(threads) + (threads == 1 ? " thread)" : " threads)");
}

KernelImpl* CpuMPCKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    if (name == ApplyMPCCollisionKernel::Name())
        return new CpuApplyMPCCollisionKernel(name, platform);
    throw OpenMMException("CpuMPCKernelFactory: no kernel named " + name);
}

void OpenMMMPC::registerHostKernelFactories() {
    // Lazily, from the first Impl's initialize: by then the openmm package has loaded its platform
    // plugins (CPU among them), which a static initializer of this library could precede.
    static std::once_flag once;
    std::call_once(once, [] {
        for (const char* name : {"Reference", "CPU"}) {
            for (int i = 0; i < Platform::getNumPlatforms(); i++) {
                Platform& platform = Platform::getPlatform(i);
                if (platform.getName() == name)
                    platform.registerKernelFactory(ApplyMPCCollisionKernel::Name(), new CpuMPCKernelFactory());
            }
        }
    });
}
