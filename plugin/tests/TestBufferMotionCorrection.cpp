// BufferForce::setMotionCorrection on the Reference platform (BufferForceImpl's host code, which the
// CPU platform runs too; the device kernel is compared with it in opencl/TestOpenCLBufferForce.cpp):
// U = tau v.F in the layer (or tau v.G with a field G of its own), and its force is -grad U.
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

/** A field for setMotionCorrectionTable with a shape unlike the table's. */
vector<double> unevenField() {
    vector<double> field(61);
    for (size_t k = 0; k < field.size(); k++)
        field[k] = 25.0 * std::cos(0.17 * k) - 8.0;
    return field;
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
void checkGradient(BufferForce* force, const vector<double>& field = {}) {
    force->setMotionCorrectionTable(field);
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

BufferForce* slabForce() {
    return new BufferForce(unevenTable(), 2.5, 1.2, 0.8);
}

BufferForce* sphereForce() {
    BufferForce* force = new BufferForce(unevenTable(), 0.0, 0.0, 0.0);
    force->setSphereGeometry(3.0, 2.0, 2.2, 0.9, 0.6);
    return force;
}

void testSlabGradient() {
    checkGradient(slabForce());
    checkGradient(slabForce(), unevenField());
}

void testSphereGradient() {
    checkGradient(sphereForce());
    checkGradient(sphereForce(), unevenField());
}

void testFieldValidation() {
    BufferForce force({1.0, 2.0, 3.0}, 3.0, 2.0, 1.0);
    ASSERT(force.getMotionCorrectionTable().empty());
    int thrown = 0;
    for (const vector<double>& bad : {vector<double>{1.0}, vector<double>{1.0, std::numeric_limits<double>::infinity()}})
        try {
            force.setMotionCorrectionTable(bad);
        }
        catch (const OpenMMException&) {
            thrown++;
        }
    ASSERT_EQUAL(2, thrown);
    // a length other than the table's is refused where the two meet: in the Context
    BufferForce* mismatched = slabForce();
    mismatched->setMotionCorrectionTable({1.0, 2.0});
    bool refused = false;
    try {
        contextFor(mismatched, positionsInTheLayer(*mismatched, 2, 1e-3, 3));
    }
    catch (const OpenMMException&) {
        refused = true;
    }
    ASSERT(refused);
}

/** The table given as the field is the default, bit for bit; a field G of its own adds the sum of tau (v.n) G(q) to U. */
void checkFieldEnergy(BufferForce* force) {
    const vector<Vec3> positions = positionsInTheLayer(*force, 12, 1e-3, 9);
    Evaluation e = contextFor(force, positions);
    force->setMotionCorrection(TAU, VELOCITY[0], VELOCITY[1], VELOCITY[2]);
    force->updateParametersInContext(*e.context);
    const State byDefault = e.context->getState(State::Forces | State::Energy);
    force->setMotionCorrectionTable(force->getTable());
    force->updateParametersInContext(*e.context);
    const State given = e.context->getState(State::Forces | State::Energy);
    ASSERT_EQUAL(byDefault.getPotentialEnergy(), given.getPotentialEnergy());
    for (size_t i = 0; i < positions.size(); i++)
        ASSERT_EQUAL_VEC(byDefault.getForces()[i], given.getForces()[i], 0.0);
    // U(G) - U(0) = sum of tau (v.n) G(q), n the normal (x-hat, or r-hat), G interpolated between nodes
    force->setMotionCorrectionTable(vector<double>(force->getTable().size(), 0.0));
    force->updateParametersInContext(*e.context);
    const double none = e.context->getState(State::Energy).getPotentialEnergy();
    const vector<double> field = unevenField();
    force->setMotionCorrectionTable(field);
    force->updateParametersInContext(*e.context);
    const double withField = e.context->getState(State::Energy).getPotentialEnergy();
    const int intervals = (int) field.size() - 1;
    const double spacing = force->usesSphereGeometry() ? 0.5 * std::min(BOX[0], std::min(BOX[1], BOX[2])) / intervals
                                                       : BOX[0] / intervals;
    double expected = 0.0;
    for (const Vec3& r : positions) {
        double q, depth;
        coordinates(*force, r, q, depth);
        const int node = (int) std::floor(q / spacing);
        const double t = q / spacing - node, g = field[node] + t * (field[node + 1] - field[node]);
        double normalVelocity = VELOCITY[0];
        if (force->usesSphereGeometry()) {
            const vector<double> c = force->getSphereCenter();
            normalVelocity = 0.0;
            for (int k = 0; k < 3; k++)
                normalVelocity += VELOCITY[k] * (r[k] - c[k] - BOX[k] * std::nearbyint((r[k] - c[k]) / BOX[k])) / q;
        }
        expected += TAU * normalVelocity * g;
    }
    // rounding only: 12 terms of |U| < 50 kJ/mol each, summed in another order
    ASSERT_NEAR_SCALED(expected, withField - none, 600.0, 1e-12);
}

void testFieldEnergy() {
    checkFieldEnergy(slabForce());
    checkFieldEnergy(sphereForce());
}

} // namespace

int main() {
    return runTests("TestBufferMotionCorrection", [] {
        testDefaultsAndValidation();
        testSlabGradient();
        testSphereGradient();
        testFieldValidation();
        testFieldEnergy();
    });
}
