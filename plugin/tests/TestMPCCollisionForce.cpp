// The MPC collision: what a rotation of the relative velocities in a cell must keep (each cell's
// momentum and kinetic energy), the rotation angle itself, independence of the thread count, and
// the force's schedule in a Context.

#include "MPCCollider.h"
#include "MPCCollisionForce.h"
#include "TestUtilities.h"
#include "internal/CollisionParams.h"
#include "openmm/Context.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include "Parallel.h"
#include <cstring>
#include <map>
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

const double CELL_SIZE = 0.7, ALPHA = 130.0 * M_PI / 180.0, KT = 1.247; // kJ/mol, 150 K
const double BOX[3] = {4.9, 2.1, 2.8};                                   // 7 x 3 x 4 cells
const uint64_t SEED = 12345;

struct Fluid {
    vector<double> positions, velocities, masses;
};

/** About 10 particles per cell, unwrapped positions, mixed masses, a drift. */
Fluid randomFluid(int n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 2.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    Fluid fluid;
    for (int i = 0; i < n; i++) {
        fluid.masses.push_back(20.0 + 40.0 * (i % 5) / 4.0);
        for (int k = 0; k < 3; k++) {
            fluid.positions.push_back(uniform(rng) * BOX[k]);
            fluid.velocities.push_back(normal(rng) * std::sqrt(KT / fluid.masses[i]) + 0.3 * (k == 0));
        }
    }
    return fluid;
}

/** The cell of each particle, from the grid shift and the box alone (as openmm_mpc/reference/collision.py bins). */
vector<int> cellsOf(const Fluid& fluid, long long collisionIndex) {
    double shift[3];
    gridShift(SEED, collisionIndex, CELL_SIZE, shift);
    vector<int> cells;
    for (size_t i = 0; i < fluid.masses.size(); i++) {
        int index[3], count[3];
        for (int k = 0; k < 3; k++) {
            count[k] = (int) std::lround(BOX[k] / CELL_SIZE);
            double s = std::fmod(fluid.positions[3 * i + k] + shift[k], BOX[k]);
            if (s < 0)
                s += BOX[k];
            index[k] = std::min((int) (s / CELL_SIZE), count[k] - 1);
        }
        cells.push_back(index[0] + count[0] * (index[1] + count[1] * index[2]));
    }
    return cells;
}

CollisionParams pureMPC(bool thermostat) {
    CollisionParams params; // default geometry: w = 0 everywhere, every cell collides (P = 1)
    params.cellSize = CELL_SIZE;
    params.rotationAngle = ALPHA;
    params.seed = SEED;
    params.thermostat = thermostat;
    params.kT = KT;
    return params;
}

struct CellTotals {
    int count = 0;
    double mass = 0, momentum[3] = {0, 0, 0}, kinetic = 0;
};

std::map<int, CellTotals> totals(const Fluid& fluid, const vector<double>& velocities, const vector<int>& cells) {
    std::map<int, CellTotals> result;
    for (size_t i = 0; i < cells.size(); i++) {
        CellTotals& t = result[cells[i]];
        t.count++;
        t.mass += fluid.masses[i];
        for (int k = 0; k < 3; k++) {
            t.momentum[k] += fluid.masses[i] * velocities[3 * i + k];
            t.kinetic += 0.5 * fluid.masses[i] * velocities[3 * i + k] * velocities[3 * i + k];
        }
    }
    return result;
}

void testConservesEachCellsMomentumAndKineticEnergy() {
    const Fluid fluid = randomFluid(840, 1);
    vector<double> velocities = fluid.velocities;
    MPCCollider collider;
    const CollisionStats stats = collider.collide(pureMPC(false), (int) fluid.masses.size(), fluid.positions.data(),
                                                  velocities.data(), fluid.masses.data(), nullptr, BOX, 7, nullptr);
    const vector<int> cells = cellsOf(fluid, 7);
    const std::map<int, CellTotals> before = totals(fluid, fluid.velocities, cells), after = totals(fluid, velocities, cells);
    ASSERT_EQUAL((long long) before.size(), stats.occupiedCells);
    long long collided = 0;
    for (const auto& entry : before) {
        const CellTotals& b = entry.second;
        const CellTotals& a = after.at(entry.first);
        collided += b.count >= 2;
        // a rotation changes each velocity by O(|v|) and the sums over ~10 particles round at ~1e-16
        // relative: 1e-12 of the cell's momentum scale (sum m |v|) leaves room without hiding a real change
        double scale = 0;
        for (size_t i = 0; i < cells.size(); i++)
            if (cells[i] == entry.first)
                scale += fluid.masses[i] * std::sqrt(KT / fluid.masses[i] * 3);
        for (int k = 0; k < 3; k++)
            ASSERT_NEAR_SCALED(b.momentum[k], a.momentum[k], scale, 1e-12);
        ASSERT_NEAR_SCALED(b.kinetic, a.kinetic, b.kinetic, 1e-12);
    }
    ASSERT_EQUAL(collided, stats.collidedCells); // P = 1: every cell with two or more particles
    ASSERT(collided > 70);
}

void testRotationAngleIsAlpha() {
    const Fluid fluid = randomFluid(840, 2);
    vector<double> velocities = fluid.velocities;
    MPCCollider collider;
    collider.collide(pureMPC(false), (int) fluid.masses.size(), fluid.positions.data(), velocities.data(),
                     fluid.masses.data(), nullptr, BOX, 3, nullptr);
    const vector<int> cells = cellsOf(fluid, 3);
    const std::map<int, CellTotals> sums = totals(fluid, fluid.velocities, cells);
    int checked = 0;
    for (const auto& entry : sums) {
        if (entry.second.count < 3)
            continue;
        // relative velocities before (r) and after (q) of the cell's members
        vector<Vec3> r, q;
        Vec3 vcm(entry.second.momentum[0], entry.second.momentum[1], entry.second.momentum[2]);
        vcm *= 1.0 / entry.second.mass;
        for (size_t i = 0; i < cells.size(); i++)
            if (cells[i] == entry.first) {
                r.push_back(Vec3(fluid.velocities[3 * i], fluid.velocities[3 * i + 1], fluid.velocities[3 * i + 2]) - vcm);
                q.push_back(Vec3(velocities[3 * i], velocities[3 * i + 1], velocities[3 * i + 2]) - vcm);
            }
        // q - r is perpendicular to the axis for every member, so two of them give the axis
        Vec3 axis = (q[0] - r[0]).cross(q[1] - r[1]);
        if (std::sqrt(axis.dot(axis)) < 1e-3 * std::sqrt((q[0] - r[0]).dot(q[0] - r[0]) * (q[1] - r[1]).dot(q[1] - r[1])))
            continue; // nearly parallel differences: a badly conditioned axis
        axis *= 1.0 / std::sqrt(axis.dot(axis));
        for (size_t m = 0; m < r.size(); m++) {
            const Vec3 rp = r[m] - axis * r[m].dot(axis), qp = q[m] - axis * q[m].dot(axis);
            if (std::sqrt(rp.dot(rp)) < 0.3 * std::sqrt(r[m].dot(r[m])))
                continue; // mostly along the axis: the angle of a short projection is ill-conditioned
            const double angle = std::atan2(std::sqrt(rp.cross(qp).dot(rp.cross(qp))), rp.dot(qp));
            // the axis comes from differences of O(1) vectors with ~1e-16 rounding, amplified by the
            // conditioning bounds above (<= ~1e3 and ~3): 1e-9 rad is far above that, far below any wrong angle
            ASSERT_EQUAL_TOL(ALPHA, angle, 1e-9);
            checked++;
        }
    }
    ASSERT(checked > 200);
}

void testResultDoesNotDependOnTheThreadCount() {
    const Fluid fluid = randomFluid(2000, 3);
    CollisionParams params = pureMPC(true); // the thermostat too, and a slab so that some cells do not collide
    params.useGeometry = true;
    params.geometry = RegionGeometry::slab(2.45, 1.4, 1.0);
    params.thermostatBufferCells = true;
    vector<double> reference = fluid.velocities;
    MPCCollider serial;
    const CollisionStats stats = serial.collide(params, 2000, fluid.positions.data(), reference.data(), fluid.masses.data(),
                                                nullptr, BOX, 11, nullptr);
    for (int threads : {2, 3, 5}) {
        Workers pool(threads);
        MPCCollider collider;
        vector<double> velocities = fluid.velocities;
        const CollisionStats s = collider.collide(params, 2000, fluid.positions.data(), velocities.data(),
                                                  fluid.masses.data(), nullptr, BOX, 11, &pool);
        ASSERT(std::memcmp(reference.data(), velocities.data(), reference.size() * sizeof(double)) == 0); // bit for bit
        ASSERT_EQUAL(stats.collidedParticles, s.collidedParticles);
    }
    ASSERT(stats.collidedCells > 0 && stats.collidedCells < stats.occupiedCells);
}

void testThermostatKeepsMomentumAndDrawsTheKineticEnergy() {
    const Fluid fluid = randomFluid(840, 4);
    vector<double> velocities = fluid.velocities;
    MPCCollider collider;
    collider.collide(pureMPC(true), 840, fluid.positions.data(), velocities.data(), fluid.masses.data(), nullptr, BOX, 5,
                     nullptr);
    const vector<int> cells = cellsOf(fluid, 5);
    const std::map<int, CellTotals> before = totals(fluid, fluid.velocities, cells), after = totals(fluid, velocities, cells);
    double relativeKinetic = 0, expectedKinetic = 0;
    for (const auto& entry : before) {
        const CellTotals& b = entry.second;
        const CellTotals& a = after.at(entry.first);
        double kineticOfMean = 0;
        for (int k = 0; k < 3; k++) {
            ASSERT_NEAR_SCALED(b.momentum[k], a.momentum[k], b.mass * 1.0, 1e-12);
            kineticOfMean += 0.5 * a.momentum[k] * a.momentum[k] / a.mass;
        }
        if (b.count >= 2) {
            relativeKinetic += a.kinetic - kineticOfMean;
            expectedKinetic += 1.5 * (b.count - 1) * KT; // the mean of the Gamma(3 (N_c - 1) / 2, kT) draw
        }
    }
    // a sum of ~80 Gamma draws with ~840 degrees of freedom in all: relative spread ~ sqrt(2 / 2500) = 3%
    ASSERT_EQUAL_TOL(1.0, relativeKinetic / expectedKinetic, 0.15);
}

void testCollidesOnScheduleInAContext() {
    const int n = 420, interval = 4;
    const Fluid fluid = randomFluid(n, 5);
    std::unique_ptr<System> system(periodicSystem(0, 0, Vec3(BOX[0], BOX[1], BOX[2])));
    for (int i = 0; i < n; i++)
        system->addParticle(fluid.masses[i]);
    MPCCollisionForce* force = new MPCCollisionForce(CELL_SIZE, interval, ALPHA, SEED);
    system->addForce(force);
    vector<Vec3> positions, velocities;
    for (int i = 0; i < n; i++) {
        positions.push_back(Vec3(fluid.positions[3 * i], fluid.positions[3 * i + 1], fluid.positions[3 * i + 2]));
        velocities.push_back(Vec3(fluid.velocities[3 * i], fluid.velocities[3 * i + 1], fluid.velocities[3 * i + 2]));
    }
    VerletIntegrator integrator(0.002);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions(positions);
    context.setVelocities(velocities);
    integrator.step(interval); // no collision yet: it comes at the start of step count 4
    ASSERT_EQUAL(-1LL, force->getLastCollisionStats(context)[0]);
    State state = context.getState(State::Velocities);
    for (int i = 0; i < n; i++)
        // no force: free flight, but Verlet recovers v as (x' - x) / dt, which rounds at ~eps |x| / (|v| dt) ~ 1e-12
        ASSERT_EQUAL_VEC(velocities[i], state.getVelocities()[i], 1e-10);
    integrator.step(1);
    const vector<long long> stats = force->getLastCollisionStats(context);
    ASSERT_EQUAL(1LL, stats[0]);
    ASSERT(stats[3] > 0);
    Vec3 before, after;
    state = context.getState(State::Velocities);
    for (int i = 0; i < n; i++) {
        before += velocities[i] * fluid.masses[i];
        after += state.getVelocities()[i] * fluid.masses[i];
    }
    ASSERT_EQUAL_VEC(before, after, 1e-12); // total momentum ~ 4e2 amu nm/ps; rounding of ~400 terms
}

} // namespace

int main() {
    return runTests("TestMPCCollisionForce", [] {
        testConservesEachCellsMomentumAndKineticEnergy();
        testRotationAngleIsAlpha();
        testResultDoesNotDependOnTheThreadCount();
        testThermostatKeepsMomentumAndDrawsTheKineticEnergy();
        testCollidesOnScheduleInAContext();
    });
}
