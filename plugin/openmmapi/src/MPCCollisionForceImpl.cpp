#include "internal/MPCCollisionForceImpl.h"
#include "internal/ImplUtilities.h"
#include "Parallel.h"
#include "openmm/OpenMMException.h"
#include "openmm/System.h"

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void MPCCollisionForceImpl::initialize(ContextImpl& context) {
    CustomCPPForceImpl::initialize(context);
    const System& system = context.getSystem();
    masses.resize(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++)
        masses[i] = system.getParticleMass(i);
    copyParameters();
    int threads = resolveThreads(context, owner.getNumThreads());
    pool = makeWorkers(threads);
}

void MPCCollisionForceImpl::updateContextState(ContextImpl& context, bool& forcesInvalid) {
    long long step = context.getStepCount();
    int interval = owner.getCollisionInterval();
    const bool collisionStep = step > 0 && step % interval == 0;
    const bool passStep = !collisionStep && passParams.thermostatOnly && owner.isThermostatPassStep(step);
    if (!collisionStep && !passStep)
        return;
    context.getPositions(positions);
    context.getVelocities(velocities);
    double box[3];
    orthorhombicBox(context, box, "MPCCollisionForce");
    const double* w = params.useGeometry ? nullptr : weights.data();
    if (collisionStep) {
        long long collisionIndex = step / interval;
        lastStats = collider.collide(params, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(), w,
                                     box, collisionIndex, pool.get());
        lastCollisionIndex = collisionIndex;
    }
    else // a thermostat pass, keyed on the step itself
        collider.collide(passParams, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(), w, box,
                         step, pool.get());
    context.setVelocities(velocities);
}

void MPCCollisionForceImpl::thermostatPassOnSubset(ContextImpl& context, long long step, int n, const double* positions,
                                                   double* velocities, const double* subsetMasses) {
    if (!passesOnSubset())
        throw OpenMMException("MPCCollisionForce: a pass on a subset needs thermostat passes and w from a region");
    double box[3];
    orthorhombicBox(context, box, "MPCCollisionForce");
    collider.collide(passParams, n, positions, velocities, subsetMasses, nullptr, box, step, pool.get());
}

vector<long long> MPCCollisionForceImpl::getLastStats() const {
    return {lastCollisionIndex, lastStats.occupiedCells, lastStats.candidateCells, lastStats.collidedCells,
            lastStats.collidedParticles};
}

void MPCCollisionForceImpl::copyParameters() {
    params = owner.collisionParams();
    passParams = params;
    passParams.thermostatOnly = owner.getThermostatPasses() > 0;
    if (!params.useGeometry) {
        checkWeights(owner.getParticleWeights(), (int) masses.size(), "MPCCollisionForce");
        weights = owner.getParticleWeights();
    }
}
