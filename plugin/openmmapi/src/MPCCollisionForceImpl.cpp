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
    if (collisionStep) {
        long long collisionIndex = step / interval;
        lastStats = collideColliding(params, box, collisionIndex);
        lastCollisionIndex = collisionIndex;
    }
    else // a thermostat pass, keyed on the step itself
        collideColliding(passParams, box, step);
    context.setVelocities(velocities);
}

CollisionStats MPCCollisionForceImpl::collideColliding(const CollisionParams& p, const double box[3], long long index) {
    const double* w = p.useGeometry ? nullptr : weights.data();
    if (colliding.size() == masses.size())
        return collider.collide(p, (int) masses.size(), &positions[0][0], &velocities[0][0], masses.data(), w, box,
                                index, pool.get());
    // Some particles never collide: collide the others alone (the random numbers are keyed on cells,
    // not particles, so the rest collide as they would without them), then put their velocities back.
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
    CollisionStats stats;
    if (n > 0)
        stats = collider.collide(p, (int) n, &collidingPositions[0][0], &collidingVelocities[0][0],
                                 collidingMasses.data(), w == nullptr ? nullptr : collidingWeights.data(), box, index,
                                 pool.get());
    for (size_t k = 0; k < n; k++)
        velocities[colliding[k]] = collidingVelocities[k];
    return stats;
}

vector<long long> MPCCollisionForceImpl::getLastStats() const {
    return {lastCollisionIndex, lastStats.occupiedCells, lastStats.candidateCells, lastStats.collidedCells,
            lastStats.collidedParticles};
}

void MPCCollisionForceImpl::copyParameters() {
    std::vector<char> collides(masses.size(), 1);
    for (int i : owner.getNonCollidingParticles()) {
        if (i >= (int) masses.size())
            throw OpenMMException("MPCCollisionForce: a non-colliding particle is not a particle of the System");
        collides[i] = 0;
    }
    colliding.clear();
    collidingMasses.clear();
    for (size_t i = 0; i < masses.size(); i++)
        if (collides[i]) {
            colliding.push_back((int) i);
            collidingMasses.push_back(masses[i]);
        }
    params = owner.collisionParams();
    passParams = params;
    passParams.thermostatOnly = owner.getThermostatPasses() > 0;
    if (!params.useGeometry) {
        checkWeights(owner.getParticleWeights(), (int) masses.size(), "MPCCollisionForce");
        weights = owner.getParticleWeights();
    }
}
