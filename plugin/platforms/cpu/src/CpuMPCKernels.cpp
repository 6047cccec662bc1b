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

void CpuApplyMPCCollisionKernel::setNonCollidingParticles(const std::vector<int>& particles) {
    std::vector<char> collides(masses.size(), 1);
    for (int i : particles)
        collides[i] = 0;
    colliding.clear();
    collidingMasses.clear();
    for (size_t i = 0; i < masses.size(); i++)
        if (collides[i]) {
            colliding.push_back((int) i);
            collidingMasses.push_back(masses[i]);
        }
}

CollisionStats CpuApplyMPCCollisionKernel::collide(ContextImpl& context, const CollisionParams& params,
                                                   const double box[3], long long index) {
    context.getPositions(positions);
    context.getVelocities(velocities);
    const double* w = params.useGeometry ? nullptr : weights.data();
    CollisionStats stats;
    if (colliding.size() == masses.size())
        stats = collider.collide(params, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(), w, box,
                                 index, pool.get());
    else {
        // Some particles never collide: collide the others alone, then put their velocities back.
        const size_t n = colliding.size();
        collidingPositions.resize(n);
        collidingVelocities.resize(n);
        collidingWeights.resize(w == nullptr ? 0 : n);
        for (size_t k = 0; k < n; k++) {
            collidingPositions[k] = positions[colliding[k]];
            collidingVelocities[k] = velocities[colliding[k]];
            if (w != nullptr)
                collidingWeights[k] = w[colliding[k]];
        }
        if (n > 0)
            stats = collider.collide(params, (int) n, &collidingPositions[0][0], &collidingVelocities[0][0],
                                     collidingMasses.data(), w == nullptr ? nullptr : collidingWeights.data(), box,
                                     index, pool.get());
        for (size_t k = 0; k < n; k++)
            velocities[colliding[k]] = collidingVelocities[k];
    }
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
