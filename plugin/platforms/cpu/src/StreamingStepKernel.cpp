#include "StreamingStepKernel.h"
#include "internal/ImplUtilities.h"
#include "internal/MPCCollisionForceImpl.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

void ReferenceStreamingStepKernel::initialize(const System& system, const MPCStreamingIntegrator& integrator) {
    const int n = system.getNumParticles();
    masses.resize(n);
    inverseMasses.resize(n);
    for (int i = 0; i < n; i++) {
        masses[i] = system.getParticleMass(i);
        inverseMasses[i] = masses[i] == 0.0 ? 0.0 : 1.0 / masses[i];
    }
}

void ReferenceStreamingStepKernel::makePlan(ContextImpl& context, int groups) {
    streaming = true;
    subsetForces.clear();
    regions.clear();
    collisions.clear();
    for (ForceImpl* impl : context.getForceImpls()) {
        if (MPCCollisionForceImpl* collision = dynamic_cast<MPCCollisionForceImpl*>(impl)) {
            collisions.push_back(collision);
            continue;
        }
        SubsetForceImpl* subset = dynamic_cast<SubsetForceImpl*>(impl);
        if (subset == nullptr || !subset->actsInRegionOnly()) {
            streaming = false; // a force that may act on any particle: every particle must be integrated
            continue;
        }
        if (groups & (1 << impl->getOwner().getForceGroup())) {
            subsetForces.push_back(subset);
            regions.push_back(subset->actingRegion());
        }
    }
}

bool ReferenceStreamingStepKernel::isCollisionStep(long long step) const {
    for (const MPCCollisionForceImpl* collision : collisions)
        if (step > 0 && step % collision->getOwner().getCollisionInterval() == 0)
            return true;
    return false;
}

bool ReferenceStreamingStepKernel::isSyncStep(long long step) const {
    if (isCollisionStep(step))
        return true;
    for (const MPCCollisionForceImpl* collision : collisions) {
        const MPCCollisionForce& force = collision->getOwner();
        if (force.getThermostatPasses() > 0 && force.isThermostatPassStep(step))
            return true;
    }
    return false;
}

long long ReferenceStreamingStepKernel::nextSyncStep(long long step, long long end) const {
    for (long long s = step + 1; s < end; s++) // at most one collision interval: the passes lie inside it
        if (isSyncStep(s))
            return s;
    return end;
}

void ReferenceStreamingStepKernel::execute(ContextImpl& context, const MPCStreamingIntegrator& integrator, int steps) {
    const int groups = integrator.getIntegrationForceGroups();
    makePlan(context, groups);
    stats.streaming = streaming;
    if (!streaming) {
        stats.numActive = (int) masses.size();
        for (int k = 0; k < steps; k++)
            fallbackStep(context, integrator);
        return;
    }
    const double dt = integrator.getStepSize();
    double box[3];
    orthorhombicBox(context, box, "MPCStreamingIntegrator");
    const long long end = data.stepCount + steps;
    // Every particle is current at the start of a call (Python may have changed positions, velocities or the region).
    anchorStep = data.stepCount;
    subsetChanged = true; // a getState() in between evaluated the forces over all particles
    bool selected = false;
    for (int k = 0; k < steps; k++) {
        const long long step = data.stepCount;
        if (isSyncStep(step)) {
            streamInactive(step, dt);
            context.updateContextState(); // the collision or thermostat pass, on current positions
            if (integrator.getMomentumRemoval() && isCollisionStep(step))
                removeMomentum();
            selected = false;
        }
        if (!selected) {
            selectActive(step, nextSyncStep(step, end), dt, integrator.getReachMargin(), box);
            selected = true;
        }
        if (integrator.getDebugChecks())
            stats.numViolations += countViolations(step, dt, box);
        computeActiveForces(context);
        for (size_t j = 0; j < active.size(); j++)
            leapfrog(active[j], activeForces[j], dt);
        data.stepCount++;
        data.time += dt;
    }
    streamInactive(data.stepCount, dt);
}

void ReferenceStreamingStepKernel::fallbackStep(ContextImpl& context, const MPCStreamingIntegrator& integrator) {
    const long long step = data.stepCount;
    context.updateContextState();
    if (integrator.getMomentumRemoval() && isCollisionStep(step))
        removeMomentum();
    context.calcForcesAndEnergy(true, false, integrator.getIntegrationForceGroups());
    const vector<Vec3>& forces = *data.forces;
    const double dt = integrator.getStepSize();
    for (size_t i = 0; i < masses.size(); i++)
        leapfrog((int) i, forces[i], dt);
    data.stepCount++;
    data.time += dt;
}

void ReferenceStreamingStepKernel::leapfrog(int i, const Vec3& f, double dt) {
    // VerletIntegrator's arithmetic on the Reference platform, operation for operation: kick, drift,
    // then the velocity recomputed from the displacement (which is where constraints would act).
    if (masses[i] == 0.0)
        return;
    Vec3& x = (*data.positions)[i];
    Vec3& v = (*data.velocities)[i];
    const double velocityScale = 1.0 / dt;
    Vec3 xPrime;
    for (int k = 0; k < 3; k++) {
        v[k] += inverseMasses[i] * f[k] * dt;
        xPrime[k] = x[k] + v[k] * dt;
    }
    for (int k = 0; k < 3; k++) {
        v[k] = velocityScale * (xPrime[k] - x[k]);
        x[k] = xPrime[k];
    }
}

void ReferenceStreamingStepKernel::computeActiveForces(ContextImpl& context) {
    const vector<Vec3>& positions = *data.positions;
    const size_t n = active.size();
    activePositions.resize(n);
    for (size_t j = 0; j < n; j++)
        activePositions[j] = positions[active[j]];
    activeForces.assign(n, Vec3());
    for (SubsetForceImpl* force : subsetForces) {
        force->computeOnSubset(context, activePositions, forceScratch, subsetChanged);
        for (size_t j = 0; j < n; j++)
            activeForces[j] += forceScratch[j];
    }
    subsetChanged = false;
}

double ReferenceStreamingStepKernel::computeKineticEnergy(ContextImpl& context, const MPCStreamingIntegrator& integrator) {
    // The leapfrog velocity is half a step behind; shift it by half a step of force, as VerletIntegrator does.
    const vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const double shift = 0.5 * integrator.getStepSize();
    double energy = 0.0;
    for (size_t i = 0; i < masses.size(); i++)
        if (masses[i] > 0) {
            Vec3 v = velocities[i] + forces[i] * (shift / masses[i]);
            energy += masses[i] * v.dot(v);
        }
    return 0.5 * energy;
}
