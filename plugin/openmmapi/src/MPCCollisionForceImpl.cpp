#include "internal/MPCCollisionForceImpl.h"
#include "internal/ImplUtilities.h"
#include "CpuMPCKernels.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/System.h"

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void MPCCollisionForceImpl::initialize(ContextImpl& context) {
    registerHostKernelFactories();
    Platform& platform = context.getPlatform();
    const std::string name = ApplyMPCCollisionKernel::Name();
    hostFallback = !platform.supportsKernels({name});
    platformName = platform.getName();
    kernel = hostFallback ? Kernel(new CpuApplyMPCCollisionKernel(name, platform)) : platform.createKernel(name, context);
    numParticles = context.getSystem().getNumParticles();
    numThreads = resolveThreads(context, owner.getNumThreads());
    kernel.getAs<ApplyMPCCollisionKernel>().initialize(context.getSystem(), numThreads);
    copyParameters();
}

void MPCCollisionForceImpl::updateContextState(ContextImpl& context, bool& forcesInvalid) {
    long long step = context.getStepCount();
    int interval = owner.getCollisionInterval();
    const bool collisionStep = step > 0 && step % interval == 0;
    const bool passStep = !collisionStep && passParams.thermostatOnly && owner.isThermostatPassStep(step);
    if (!collisionStep && !passStep)
        return;
    double box[3];
    orthorhombicBox(context, box, "MPCCollisionForce");
    ApplyMPCCollisionKernel& collision = kernel.getAs<ApplyMPCCollisionKernel>();
    if (collisionStep) {
        long long collisionIndex = step / interval;
        lastStats = collision.collide(context, params, box, collisionIndex);
        lastCollisionIndex = collisionIndex;
    }
    else // a thermostat pass, keyed on the step itself
        collision.collide(context, passParams, box, step);
}

void MPCCollisionForceImpl::updateParametersInContext(ContextImpl& context) {
    copyParameters();
}

void MPCCollisionForceImpl::thermostatPassOnSubset(ContextImpl& context, long long step, int n, const double* positions,
                                                   double* velocities, const double* subsetMasses) {
    if (!passesOnSubset())
        throw OpenMMException("MPCCollisionForce: a pass on a subset needs thermostat passes and w from a region");
    if (!subsetCollider) {
        subsetCollider.reset(new MPCCollider());
        subsetPool = makeWorkers(numThreads);
    }
    double box[3];
    orthorhombicBox(context, box, "MPCCollisionForce");
    subsetCollider->collide(passParams, n, positions, velocities, subsetMasses, nullptr, box, step, subsetPool.get());
}

vector<long long> MPCCollisionForceImpl::getLastStats() const {
    return {lastCollisionIndex, lastStats.occupiedCells, lastStats.candidateCells, lastStats.collidedCells,
            lastStats.collidedParticles};
}

std::string MPCCollisionForceImpl::describeKernel() const {
    const std::string description = kernel.getAs<ApplyMPCCollisionKernel>().describe();
    if (!hostFallback)
        return description;
    return description + " on the host (no device kernel loaded for the " + platformName +
           " platform)";
}

void MPCCollisionForceImpl::copyParameters() {
    for (int i : owner.getNonCollidingParticles())
        if (i >= numParticles)
            throw OpenMMException("MPCCollisionForce: a non-colliding particle is not a particle of the System");
    kernel.getAs<ApplyMPCCollisionKernel>().setNonCollidingParticles(owner.getNonCollidingParticles());
    params = owner.collisionParams();
    passParams = params;
    passParams.thermostatOnly = owner.getThermostatPasses() > 0;
    if (!params.useGeometry) {
        checkWeights(owner.getParticleWeights(), numParticles, "MPCCollisionForce");
        kernel.getAs<ApplyMPCCollisionKernel>().setParticleWeights(owner.getParticleWeights());
    }
}
