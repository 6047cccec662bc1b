#include "StreamingStepKernel.h"
#include "openmm/CMMotionRemover.h"
#include "internal/ImplUtilities.h"
#include "internal/MPCCollisionForceImpl.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <cmath>
#include <cstring>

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

void ReferenceStreamingStepKernel::makePlan(ContextImpl& context, const MPCStreamingIntegrator& integrator) {
    const int groups = integrator.getIntegrationForceGroups();
    const bool foreignOnSolute = integrator.getForeignForcesOnSolute();
    team = makeWorkers(resolveThreads(context, 0));
    streaming = true;
    subsetForces.clear();
    regions.clear();
    clearances.clear();
    collisions.clear();
    solute.clear();
    bool anyPasses = false, anyForeign = false;
    passesOnActive = true;
    for (ForceImpl* impl : context.getForceImpls()) {
        if (MPCCollisionForceImpl* collision = dynamic_cast<MPCCollisionForceImpl*>(impl)) {
            collisions.push_back(collision);
            const MPCCollisionForce& force = collision->getOwner();
            if (force.getThermostatPasses() > 0) {
                anyPasses = true;
                passesOnActive = passesOnActive && collision->passesOnSubset();
                // A pass touches the cells with w(r_cm) > 0, whose particles lie within one cell extent
                // of the region: those must be active for the pass to run on the active set alone.
                const RegionGeometry& region = collision->collisionRegion();
                const double extent = region.sphere ? std::sqrt(3.0) * force.getCellSize() : force.getCellSize();
                clearances.push_back({region, false, extent}); // merged below once passesOnActive is known
            }
            continue;
        }
        SubsetForceImpl* subset = dynamic_cast<SubsetForceImpl*>(impl);
        if (subset == nullptr) {
            // Another force: with foreignOnSolute it is taken to act on the solute only (the caller
            // restricted it), else it may act on any particle and every particle must be integrated.
            // A CMMotionRemover moves every particle whatever it is told.
            anyForeign = true;
            if (!foreignOnSolute || dynamic_cast<const CMMotionRemover*>(&impl->getOwner()) != nullptr)
                streaming = false;
            continue;
        }
        if (!subset->actsInRegionOnly()) {
            streaming = false; // per-particle w: the force may act on any particle
            continue;
        }
        if (groups & (1 << impl->getOwner().getForceGroup())) {
            subsetForces.push_back(subset);
            regions.push_back(subset->actingRegion());
            addClearance(subset->actingRegion(), true, -1.0);
            const vector<int> particles = subset->soluteParticles();
            solute.insert(solute.end(), particles.begin(), particles.end());
        }
    }
    std::sort(solute.begin(), solute.end());
    solute.erase(std::unique(solute.begin(), solute.end()), solute.end());
    // Foreign forces need a solute to act on: without one there is nothing they could be restricted to.
    evaluateForeign = anyForeign && streaming;
    groupsForForeign = groups;
    if (evaluateForeign && solute.empty())
        streaming = evaluateForeign = false;
    isSolute.assign(masses.size(), 0);
    for (int i : solute)
        isSolute[i] = 1;
    prepareSoluteContext(context, integrator);
    nonColliding.assign(masses.size(), 0);
    for (MPCCollisionForceImpl* collision : collisions)
        for (int i : collision->getOwner().getNonCollidingParticles())
            nonColliding[i] = 1;
    passesOnActive = passesOnActive && anyPasses;
    // The pass requirements were pushed first, unmerged; merge them (or drop them when the passes are sync steps).
    vector<Clearance> all;
    all.swap(clearances);
    for (const Clearance& c : all) {
        if (c.force)
            addClearance(c.region, true, -1.0);
        if (c.passExtra >= 0.0 && passesOnActive)
            addClearance(c.region, false, c.passExtra);
    }
}

/** Bit-for-bit equality (memcmp: faster than comparing doubles, and stricter). */
static bool sameBits(const vector<Vec3>& a, const vector<Vec3>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0);
}

static bool sameRegion(const RegionGeometry& a, const RegionGeometry& b) {
    return a.sphere == b.sphere && a.inner == b.inner && a.bufferWidth == b.bufferWidth && a.center[0] == b.center[0] &&
           (!a.sphere || (a.center[1] == b.center[1] && a.center[2] == b.center[2]));
}

void ReferenceStreamingStepKernel::addClearance(const RegionGeometry& region, bool force, double passExtra) {
    for (Clearance& c : clearances)
        if (sameRegion(c.region, region)) {
            c.force = c.force || force;
            c.passExtra = std::max(c.passExtra, passExtra);
            return;
        }
    clearances.push_back({region, force, passExtra});
}

bool ReferenceStreamingStepKernel::isCollisionStep(long long step) const {
    for (const MPCCollisionForceImpl* collision : collisions)
        if (step > 0 && step % collision->getOwner().getCollisionInterval() == 0)
            return true;
    return false;
}

bool ReferenceStreamingStepKernel::isPassStep(long long step) const {
    for (const MPCCollisionForceImpl* collision : collisions) {
        const MPCCollisionForce& force = collision->getOwner();
        const bool collisionStep = step > 0 && step % force.getCollisionInterval() == 0;
        if (!collisionStep && force.getThermostatPasses() > 0 && force.isThermostatPassStep(step))
            return true;
    }
    return false;
}

bool ReferenceStreamingStepKernel::isSyncStep(long long step) const {
    return isCollisionStep(step) || (!passesOnActive && isPassStep(step));
}

void ReferenceStreamingStepKernel::execute(ContextImpl& context, const MPCStreamingIntegrator& integrator, int steps) {
    makePlan(context, integrator);
    stats.streaming = streaming;
    stats.soluteContext = streaming && useSoluteContext;
    if (!streaming) {
        hasContinuation = false;
        stats.numActive = stats.numForced = (int) masses.size();
        for (int k = 0; k < steps; k++)
            fallbackStep(context, integrator);
        return;
    }
    const double dt = integrator.getStepSize(), margin = integrator.getReachMargin();
    double box[3];
    orthorhombicBox(context, box, "MPCStreamingIntegrator");
    const long long end = data.stepCount + steps;
    // Where the Context holds what the last call left, the flights go on from their anchors, so where
    // step() calls end does not change the trajectory; else every particle is current and is selected afresh.
    bool selected = continues(box);
    if (!selected)
        anchorStep = driftAnchorStep = data.stepCount;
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
            selectActive(step, horizonEnd(step, end), dt, margin, box);
            selected = true;
        }
        // The pass's velocities, before this step's forces (as in updateContextState).
        if (passesOnActive && isPassStep(step) && passOnActive(context, step, dt, margin, box)) {
            streamInactive(step, dt);
            selectActive(step, horizonEnd(step, end), dt, margin, box);
        }
        if (integrator.getDebugChecks())
            stats.numViolations += countViolations(step, dt, box);
        computeActiveForces(context);
        leapfrogActive(dt);
        data.stepCount++;
        data.time += dt;
    }
    leaveCurrent(dt, box);
}

long long ReferenceStreamingStepKernel::horizonEnd(long long step, long long callEnd) const {
    if (collisions.empty()) // nothing resets the velocities: the selection holds to the end of the call
        return callEnd;
    for (long long s = step + 1;; s++) // within one collision interval
        if (isSyncStep(s))
            return s;
}

void ReferenceStreamingStepKernel::leaveCurrent(double dt, const double box[3]) {
    vector<Vec3>& positions = *data.positions;
    const vector<Vec3>& velocities = *data.velocities;
    const long long now = data.stepCount;
    for (int set = 0; set < 2; set++) {
        const vector<int>& particles = set == 0 ? inactive : drifting;
        vector<Vec3>& saved = set == 0 ? savedInactive : savedDrifting;
        // The same expression as stream(), so that continuing from the anchors gives these values again.
        const double flight = (double) (now - (set == 0 ? anchorStep : driftAnchorStep)) * dt;
        saved.resize(particles.size());
        for (size_t j = 0; j < particles.size(); j++) {
            const int i = particles[j];
            saved[j] = positions[i];
            if (masses[i] != 0.0)
                positions[i] += velocities[i] * flight;
        }
    }
    writtenPositions = positions;
    writtenVelocities = velocities;
    writtenClearances = clearances;
    for (int k = 0; k < 3; k++)
        writtenBox[k] = box[k];
    writtenStep = now;
    hasContinuation = true;
}

bool ReferenceStreamingStepKernel::continues(const double box[3]) {
    if (!hasContinuation)
        return false;
    hasContinuation = false;
    if (data.stepCount != writtenStep || (data.stepCount >= selectionEnd && !isSyncStep(data.stepCount)))
        return false;
    for (int k = 0; k < 3; k++)
        if (box[k] != writtenBox[k])
            return false;
    if (clearances.size() != writtenClearances.size())
        return false;
    for (size_t c = 0; c < clearances.size(); c++)
        if (!sameRegion(clearances[c].region, writtenClearances[c].region) || clearances[c].force != writtenClearances[c].force ||
            clearances[c].passExtra != writtenClearances[c].passExtra)
            return false;
    // Exact comparison: anything Python set (positions, velocities, another checkpoint) ends the continuation.
    if (!sameBits(*data.positions, writtenPositions) || !sameBits(*data.velocities, writtenVelocities))
        return false;
    vector<Vec3>& positions = *data.positions;
    for (size_t j = 0; j < inactive.size(); j++)
        positions[inactive[j]] = savedInactive[j];
    for (size_t j = 0; j < drifting.size(); j++)
        positions[drifting[j]] = savedDrifting[j];
    return true;
}

// VerletIntegrator's arithmetic on the Reference platform, operation for operation: kick, drift,
// then the velocity recomputed from the displacement (which is where constraints would act).
static inline void leapfrogOne(Vec3& x, Vec3& v, const Vec3& f, double inverseMass, double dt, double velocityScale) {
    double xPrime[3];
    for (int k = 0; k < 3; k++) {
        v[k] += inverseMass * f[k] * dt;
        xPrime[k] = x[k] + v[k] * dt;
    }
    for (int k = 0; k < 3; k++) {
        v[k] = velocityScale * (xPrime[k] - x[k]);
        x[k] = xPrime[k];
    }
}

void ReferenceStreamingStepKernel::fallbackStep(ContextImpl& context, const MPCStreamingIntegrator& integrator) {
    const long long step = data.stepCount;
    context.updateContextState();
    if (integrator.getMomentumRemoval() && isCollisionStep(step))
        removeMomentum();
    context.calcForcesAndEnergy(true, false, integrator.getIntegrationForceGroups());
    const vector<Vec3>& forces = *data.forces;
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    const double dt = integrator.getStepSize(), velocityScale = 1.0 / dt;
    for (size_t i = 0; i < masses.size(); i++)
        if (masses[i] != 0.0)
            leapfrogOne(positions[i], velocities[i], forces[i], inverseMasses[i], dt, velocityScale);
    data.stepCount++;
    data.time += dt;
}

void ReferenceStreamingStepKernel::leapfrogActive(double dt) {
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    const double velocityScale = 1.0 / dt;
    parallelRanges(team.get(), forced.size(), [&](size_t begin, size_t end) {
        for (size_t j = begin; j < end; j++) {
            const int i = forced[j];
            if (masses[i] != 0.0)
                leapfrogOne(positions[i], velocities[i], activeForces[j], inverseMasses[i], dt, velocityScale);
        }
    });

}

void ReferenceStreamingStepKernel::computeActiveForces(ContextImpl& context) {
    const vector<Vec3>& positions = *data.positions;
    const size_t n = forced.size();
    activePositions.resize(n);
    parallelRanges(team.get(), n, [&](size_t begin, size_t end) {
        for (size_t j = begin; j < end; j++)
            activePositions[j] = positions[forced[j]];
    });
    // 0 + F1 + F2 ... in the Context's order, as OpenMM adds each force's array to a zeroed one.
    activeForces.assign(n, Vec3());
    if (evaluateForeign && useSoluteContext) {
        // The solute's own forces from its private Context; they act on the solute alone.
        foreignForcesOnSolute(context);
        for (size_t k = 0; k < soluteSystemParticles.size(); k++) { // every solute particle is forced
            const size_t j = std::lower_bound(forced.begin(), forced.end(), soluteSystemParticles[k]) - forced.begin();
            if (j == n || forced[j] != soluteSystemParticles[k])
                throw OpenMMException("MPCStreamingIntegrator: a solute particle is not among the forced ones");
            activeForces[j] = soluteForces[k];
        }
    }
    else if (evaluateForeign) {
        // The other forces (the solute's own) through the Context; they act on the solute alone, which is
        // current (forced); the inactive particles' stale positions they do not read.
        foreignForcesThroughContext(context);
        const vector<Vec3>& foreign = *data.forces;
        for (size_t j = 0; j < n; j++)
            activeForces[j] = foreign[forced[j]];
    }
    for (SubsetForceImpl* force : subsetForces) {
        force->computeOnSubset(context, forced, activePositions, forceScratch, subsetChanged);
        parallelRanges(team.get(), n, [&](size_t begin, size_t end) {
            for (size_t j = begin; j < end; j++)
                activeForces[j] += forceScratch[j];
        });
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
