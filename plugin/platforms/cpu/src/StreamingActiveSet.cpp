// The active set of MPCStreamingIntegrator: which particles need every MD step, the straight-line
// flight of the others, a thermostat pass on the active set, the debug check and the momentum removal.

#include "StreamingStepKernel.h"
#include "internal/MPCCollisionForceImpl.h"
#include <algorithm>
#include <cmath>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

/** The minimum image of delta, rounding ties either way (the selection has a margin; std::floor inlines, nearbyint does not). */
inline double image(double delta, double box, double inverseBox) {
    return delta - box * std::floor(delta * inverseBox + 0.5);
}

/** How far outside the region's outer edge (inner + buffer) r lies (negative inside), and the speed
 *  at which that distance can shrink: |v_x| for a slab, |v| for a sphere. */
inline double clearance(const RegionGeometry& region, const Vec3& r, const Vec3& v, const double box[3],
                        const double inverseBox[3], double& speed) {
    const double outer = region.inner + region.bufferWidth;
    if (!region.sphere) {
        speed = std::fabs(v[0]);
        return std::fabs(image(r[0] - region.center[0], box[0], inverseBox[0])) - outer;
    }
    speed = std::sqrt(v.dot(v));
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
        const double d = image(r[k] - region.center[k], box[k], inverseBox[k]);
        d2 += d * d;
    }
    return std::sqrt(d2) - outer;
}

/** Whether any force can act at r: w > 0 or inside a hybrid layer. */
inline bool reachable(const vector<RegionGeometry>& regions, const Vec3& r, const double box[3]) {
    const double position[3] = {r[0], r[1], r[2]};
    for (const RegionGeometry& region : regions)
        if (region.weight(position, box) > 0.0 || region.inBuffer(position, box))
            return true;
    return false;
}

/**
 * With thermostat passes on the active set, the forced bound allows for speeds up to this many times a
 * particle's present one. A pass rescales a drifting particle's speed, and one that might then reach a
 * force before the next sync step makes the pass select the sets afresh, which rebuilds the forced LJ
 * list. MBS draws a cell's kinetic energy anew; with about seven particles a cell (the example's 0.7 nm
 * cells) a draw more than quadruples it in 0.3% of cells, so with 2 a pass rarely needs a new selection.
 */
constexpr double PASS_SPEED_ALLOWANCE = 2.0;

} // namespace

void ReferenceStreamingStepKernel::selectActive(long long step, long long horizonEnd, double dt, double margin,
                                                const double box[3]) {
    const vector<Vec3>& positions = *data.positions;
    const vector<Vec3>& velocities = *data.velocities;
    // Forces are evaluated at steps step ... horizonEnd - 1; (horizonEnd - step) dt is one step more than
    // the flight before the last of them, which is the first part of the margin.
    const double horizon = (double) (horizonEnd - step) * dt;
    const double forceHorizon = passesOnActive ? PASS_SPEED_ALLOWANCE * horizon : horizon;
    previousForced.swap(forced);
    active.clear();
    forced.clear();
    drifting.clear();
    inactive.clear();
    const int n = (int) masses.size();
    const double inverseBox[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
    for (int i = 0; i < n; i++) {
        // forced: may feel a force before horizonEnd; drifting: feels none but may be in a cell that a
        // thermostat pass touches; inactive: neither.
        bool force = isSolute[i] != 0, pass = false; // the solute: always (its own forces act anywhere)
        for (const Clearance& c : clearances) {
            double speed;
            const double distance = clearance(c.region, positions[i], velocities[i], box, inverseBox, speed);
            force = force || (c.force && distance - speed * forceHorizon - margin <= 0.0);
            pass = pass || distance - speed * horizon - margin <= c.passExtra;
        }
        if (force || pass)
            active.push_back(i);
        (force ? forced : pass ? drifting : inactive).push_back(i);
    }
    subsetChanged = subsetChanged || forced != previousForced;
    anchorStep = driftAnchorStep = step;
    selectionEnd = horizonEnd;
    stats.numActive = (int) active.size();
    stats.numForced = (int) forced.size();
    stats.numSelections++;
}

void ReferenceStreamingStepKernel::stream(const vector<int>& particles, long long& anchor, long long toStep, double dt) {
    if (toStep == anchor)
        return;
    vector<Vec3>& positions = *data.positions;
    const vector<Vec3>& velocities = *data.velocities;
    // No force acts on them between anchor and toStep, so leapfrog is a straight line; one
    // multiplication instead of toStep - anchor additions (the difference is rounding).
    const double flight = (double) (toStep - anchor) * dt;
    for (int i : particles)
        if (masses[i] != 0.0)
            positions[i] += velocities[i] * flight;
    anchor = toStep;
}

void ReferenceStreamingStepKernel::streamInactive(long long toStep, double dt) {
    stream(inactive, anchorStep, toStep, dt);
    stream(drifting, driftAnchorStep, toStep, dt);
}

bool ReferenceStreamingStepKernel::mayFeelForce(int i, long long step, double dt, double margin, const double box[3]) const {
    if (isSolute[i])
        return true;
    const double horizon = (double) (selectionEnd - step) * dt;
    const double inverseBox[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
    for (const Clearance& c : clearances) {
        double speed;
        if (c.force &&
            clearance(c.region, (*data.positions)[i], (*data.velocities)[i], box, inverseBox, speed) <= speed * horizon + margin)
            return true;
    }
    return false;
}

bool ReferenceStreamingStepKernel::passOnActive(ContextImpl& context, long long step, double dt, double margin,
                                                const double box[3]) {
    stream(drifting, driftAnchorStep, step, dt);
    const vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    // The active particles that collide (not a solute): those the pass sees, as the full pass on the
    // Context collides the colliding particles only.
    passMembers.clear();
    for (int i : active)
        if (!nonColliding[i])
            passMembers.push_back(i);
    const size_t n = passMembers.size();
    if (n == 0)
        return false;
    activePositions.resize(n);
    activeVelocities.resize(n);
    activeMasses.resize(n);
    parallelRanges(team.get(), n, [&](size_t begin, size_t end) {
        for (size_t j = begin; j < end; j++) {
            activePositions[j] = positions[passMembers[j]];
            activeVelocities[j] = velocities[passMembers[j]];
            activeMasses[j] = masses[passMembers[j]];
        }
    });
    for (MPCCollisionForceImpl* collision : collisions) {
        const MPCCollisionForce& force = collision->getOwner();
        const bool collisionStep = step > 0 && step % force.getCollisionInterval() == 0;
        if (!collisionStep && force.getThermostatPasses() > 0 && force.isThermostatPassStep(step))
            collision->thermostatPassOnSubset(context, step, (int) n, &activePositions[0][0], &activeVelocities[0][0],
                                              activeMasses.data());
    }
    threadReselect.assign(threadCount(team.get()), 0);
    parallel(team.get(), [&](int thread, int numThreads) {
        size_t begin, end;
        threadRange(n, thread, numThreads, begin, end);
        if (begin == end)
            return;
        bool reselect = false;
        // walks forced alongside the pass's members (both in index order)
        size_t f = std::lower_bound(forced.begin(), forced.end(), passMembers[begin]) - forced.begin();
        for (size_t j = begin; j < end; j++) {
            const int i = passMembers[j];
            while (f < forced.size() && forced[f] < i)
                f++;
            const bool isForced = f < forced.size() && forced[f] == i;
            if (isForced || velocities[i] == activeVelocities[j]) {
                velocities[i] = activeVelocities[j];
                continue;
            }
            // A drifting particle rescaled by the pass: its reach was bounded with the old speed.
            velocities[i] = activeVelocities[j];
            reselect = reselect || mayFeelForce(i, step, dt, margin, box);
        }
        threadReselect[thread] = reselect;
    });
    return std::find(threadReselect.begin(), threadReselect.end(), 1) != threadReselect.end();
}

long long ReferenceStreamingStepKernel::countViolations(long long step, double dt, const double box[3]) const {
    const vector<Vec3>& positions = *data.positions;
    const vector<Vec3>& velocities = *data.velocities;
    long long violations = 0;
    for (const vector<int>* particles : {&inactive, &drifting}) {
        const double flight = (double) (step - (particles == &inactive ? anchorStep : driftAnchorStep)) * dt;
        for (int i : *particles) {
            const Vec3 r = masses[i] != 0.0 ? positions[i] + velocities[i] * flight : positions[i];
            violations += reachable(regions, r, box) ? 1 : 0;
        }
    }
    return violations;
}

void ReferenceStreamingStepKernel::removeMomentum() {
    vector<Vec3>& velocities = *data.velocities;
    Vec3 momentum;
    double mass = 0.0;
    for (size_t i = 0; i < masses.size(); i++) {
        momentum += velocities[i] * masses[i];
        mass += masses[i];
    }
    if (mass == 0.0)
        return;
    const Vec3 drift = momentum / mass;
    for (size_t i = 0; i < masses.size(); i++)
        if (masses[i] != 0.0)
            velocities[i] -= drift;
}
