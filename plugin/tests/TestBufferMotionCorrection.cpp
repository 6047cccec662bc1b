// BufferForce::setMotionCorrection on the Reference platform (BufferForceImpl's host code, which the
// CPU platform runs too; the device kernel is compared with it in opencl/TestOpenCLBufferForce.cpp):
// U = tau v.F in the layer, and its force is -grad U.
//
// The force is checked against central differences of the energy. The table is linearly interpolated,
// so within one table interval and away from the layer's surfaces the energy of a particle is a smooth
// function whose third derivatives are bounded by those of the interpolant's integral (a quadratic in
// the coordinate) times the smooth r-hat factors: the central difference's truncation error,
// step^2/6 |U'''|, is under 1e-9 kJ/mol/nm at step 1e-5 nm for these tables and geometries. Rounding
// adds about 2 u |U| / (2 step), u = 2^-53: 1e-8 kJ/mol/nm for |U| < 1000 kJ/mol (24 particles, |U| < 50
// each). Positions are kept 1e-3 nm from every table node and surface, farther than the step. The
// tolerance, 1e-6 of the largest force component (about 45 kJ/mol/nm), is above both by 1000 or more.

#include "BufferForce.h"
#include "TestUtilities.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include <cmath>
#include <limits>
#include <memory>
#include <random>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

const Vec3 BOX(6.0, 4.0, 4.5);
const double TAU = 0.4, VELOCITY[3] = {0.05, -0.02, 0.03};

vector<double> unevenTable() {
    vector<double> table(61);
    for (size_t k = 0; k < table.size(); k++)
        table[k] = 40.0 * std::sin(0.3 * k) + 5.0;
    return table;
}

/** The particle's coordinate along the table (x, or r) and its depth into the layer. */
void coordinates(const BufferForce& force, const Vec3& r, double& q, double& depth) {
    if (force.usesSphereGeometry()) {
        const vector<double> c = force.getSphereCenter();
        double d2 = 0.0;
        for (int k = 0; k < 3; k++) {
            const double d = r[k] - c[k] - BOX[k] * std::nearbyint((r[k] - c[k]) / BOX[k]);
            d2 += d * d;
        }
        q = std::sqrt(d2);
        depth = q - force.getAtomisticRadius();
    }
    else {
        q = r[0] - BOX[0] * std::floor(r[0] / BOX[0]);
        const double d = r[0] - force.getSlabCenter() - BOX[0] * std::nearbyint((r[0] - force.getSlabCenter()) / BOX[0]);
        depth = std::fabs(d) - 0.5 * force.getAtomisticWidth();
    }
}

/** n positions inside the layer, each at least margin from a surface and from a table node. */
vector<Vec3> positionsInTheLayer(const BufferForce& force, int n, double margin, unsigned seed) {
    const int intervals = (int) force.getTable().size() - 1;
    const double spacing = force.usesSphereGeometry() ? 0.5 * std::min(BOX[0], std::min(BOX[1], BOX[2])) / intervals
                                                      : BOX[0] / intervals;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    vector<Vec3> positions;
    while ((int) positions.size() < n) {
        const Vec3 r(uniform(rng) * BOX[0], uniform(rng) * BOX[1], uniform(rng) * BOX[2]);
        double q, depth;
        coordinates(force, r, q, depth);
        const double toNode = std::fabs(q / spacing - std::nearbyint(q / spacing)) * spacing;
        if (depth > margin && depth < force.getBufferWidth() - margin && toNode > margin)
            positions.push_back(r);
    }
    return positions;
}

struct Evaluation {
    std::unique_ptr<System> system;
    std::unique_ptr<VerletIntegrator> integrator;
    std::unique_ptr<Context> context;
};

Evaluation contextFor(BufferForce* force, const vector<Vec3>& positions) {
    Evaluation e;
    e.system.reset(periodicSystem((int) positions.size(), 39.948, BOX));
    e.system->addForce(force);
    e.integrator.reset(new VerletIntegrator(0.001));
    e.context.reset(new Context(*e.system, *e.integrator, Platform::getPlatformByName("Reference")));
    e.context->setPositions(positions);
    return e;
}

void testDefaultsAndValidation() {
    BufferForce force({1.0, 2.0}, 3.0, 2.0, 1.0);
    ASSERT_EQUAL(0.0, force.getMotionCorrectionTime());
    ASSERT_EQUAL(0.0, force.getRegionVelocity()[0]);
    force.setMotionCorrection(0.3, 0.1, -0.2, 0.05);
    ASSERT_EQUAL(0.3, force.getMotionCorrectionTime());
    ASSERT_EQUAL(-0.2, force.getRegionVelocity()[1]);
    bool thrown = false;
    try {
        force.setMotionCorrection(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0);
    }
    catch (const OpenMMException&) {
        thrown = true;
    }
    ASSERT(thrown);
}

/** The force with the correction is -grad U (central differences), and without velocity it is the plain table's. */
void checkGradient(BufferForce* force) {
    const vector<Vec3> positions = positionsInTheLayer(*force, 24, 1e-3, 5);
    Evaluation e = contextFor(force, positions);
    const vector<Vec3> plain = e.context->getState(State::Forces).getForces();
    force->setMotionCorrection(TAU, 0.0, 0.0, 0.0);
    force->updateParametersInContext(*e.context);
    const vector<Vec3> still = e.context->getState(State::Forces).getForces();
    for (size_t i = 0; i < positions.size(); i++)
        ASSERT_EQUAL_VEC(plain[i], still[i], 0.0); // v = 0: nothing added, bit for bit
    force->setMotionCorrection(TAU, VELOCITY[0], VELOCITY[1], VELOCITY[2]);
    force->updateParametersInContext(*e.context);
    const vector<Vec3> corrected = e.context->getState(State::Forces).getForces();
    double largest = 0.0, changed = 0.0;
    for (size_t i = 0; i < positions.size(); i++)
        for (int k = 0; k < 3; k++) {
            largest = std::max(largest, std::fabs(corrected[i][k]));
            changed = std::max(changed, std::fabs(corrected[i][k] - plain[i][k]));
        }
    ASSERT(changed > 1e-3 * largest); // the correction is there to be checked
    const double step = 1e-5;
    vector<Vec3> moved = positions;
    for (size_t i = 0; i < positions.size(); i++)
        for (int k = 0; k < 3; k++) {
            moved[i][k] = positions[i][k] + step;
            e.context->setPositions(moved);
            const double up = e.context->getState(State::Energy).getPotentialEnergy();
            moved[i][k] = positions[i][k] - step;
            e.context->setPositions(moved);
            const double down = e.context->getState(State::Energy).getPotentialEnergy();
            moved[i][k] = positions[i][k];
            ASSERT_NEAR_SCALED(-(up - down) / (2 * step), corrected[i][k], largest, 1e-6);
        }
}

void testSlabGradient() {
    checkGradient(new BufferForce(unevenTable(), 2.5, 1.2, 0.8));
}

void testSphereGradient() {
    BufferForce* force = new BufferForce(unevenTable(), 0.0, 0.0, 0.0);
    force->setSphereGeometry(3.0, 2.0, 2.2, 0.9, 0.6);
    checkGradient(force);
}

} // namespace

int main() {
    return runTests("TestBufferMotionCorrection", [] {
        testDefaultsAndValidation();
        testSlabGradient();
        testSphereGradient();
    });
}
