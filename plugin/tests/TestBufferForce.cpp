// BufferForce on the Reference platform: the force is the table interpolant inside the hybrid
// layers (0 < w < 1), widened by the core reach where one is set, and exactly zero elsewhere; the
// energy is minus its integral.

#include "BufferForce.h"
#include "TestUtilities.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

// The hybrid layers (0 < w < 1) are 1 < |x - 3| < 2: x in (1, 2) and (4, 5).
const double BOX_X = 6.0, CENTER = 3.0, ATOMISTIC = 2.0, BUFFER = 1.0;
// F at the nodes x = 0, 1, ..., 6 (spacing h = 1 nm)
const vector<double> TABLE = {0.5, -1.0, 2.0, 3.0, -4.0, 1.5, 0.25};

/** The interpolant and minus its integral from 0, computed here from the table alone. */
void expected(double x, double& force, double& energy) {
    const int node = (int) std::floor(x);
    const double t = x - node, f0 = TABLE[node], f1 = TABLE[node + 1];
    force = f0 + t * (f1 - f0);
    double integral = 0.0;
    for (int k = 0; k < node; k++)
        integral += 0.5 * (TABLE[k] + TABLE[k + 1]);
    integral += t * f0 + 0.5 * t * t * (f1 - f0);
    energy = -integral;
}

/** Particles at the given x, spread in y (0.1 nm apart) so that none overlap. */
vector<Vec3> onALine(const vector<double>& xs) {
    vector<Vec3> positions;
    for (size_t i = 0; i < xs.size(); i++)
        positions.push_back(Vec3(xs[i], 0.1 * i, 0.2));
    return positions;
}

void testForceIsTheInterpolantInsideTheLayersOnly() {
    // inside a layer (0 < w < 1): |x - 3| in (1, 2); outside: the atomistic core, the MPC side, the edges
    const vector<double> inside = {1.25, 1.5, 1.9, 4.1, 4.5, 4.999};
    const vector<double> outside = {0.3, 0.999, 2.0, 2.5, 3.0, 3.7, 4.0, 5.0, 5.5};
    vector<double> xs = inside;
    xs.insert(xs.end(), outside.begin(), outside.end());
    ReferenceForceContext setup(new BufferForce(TABLE, CENTER, ATOMISTIC, BUFFER), onALine(xs), 40.0, Vec3(BOX_X, 3.0, 3.0));
    State state = setup.context->getState(State::Forces | State::Energy);
    double totalEnergy = 0.0;
    for (size_t i = 0; i < inside.size(); i++) {
        double force, energy;
        expected(inside[i], force, energy);
        totalEnergy += energy;
        // the same few operations in another order: a few ulps of the table's magnitude (4 kJ/mol/nm)
        ASSERT_NEAR_SCALED(force, state.getForces()[i][0], 4.0, 1e-14);
        ASSERT_EQUAL(0.0, state.getForces()[i][1]);
        ASSERT_EQUAL(0.0, state.getForces()[i][2]);
    }
    for (size_t i = inside.size(); i < xs.size(); i++)
        ASSERT_EQUAL_VEC(Vec3(), state.getForces()[i], 0.0); // exactly zero outside 0 < w < 1
    ASSERT_NEAR_SCALED(totalEnergy, state.getPotentialEnergy(), 10.0, 1e-13);
}

void testEnergyIsMinusTheIntegralOfTheForce() {
    // central difference of U over 2e-6 nm against F: the interpolant is linear, so the only error is rounding
    std::unique_ptr<System> system(periodicSystem(1, 40.0, Vec3(BOX_X, 3.0, 3.0)));
    system->addForce(new BufferForce(TABLE, CENTER, ATOMISTIC, BUFFER));
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    const double delta = 1e-6;
    for (double x : {1.3, 1.7, 4.2, 4.8}) {
        context.setPositions({Vec3(x, 1, 1)});
        const double force = context.getState(State::Forces).getForces()[0][0];
        context.setPositions({Vec3(x + delta, 1, 1)});
        const double up = context.getState(State::Energy).getPotentialEnergy();
        context.setPositions({Vec3(x - delta, 1, 1)});
        const double down = context.getState(State::Energy).getPotentialEnergy();
        ASSERT_NEAR_SCALED(force, -(up - down) / (2 * delta), 4.0, 1e-8);
    }
}

void testUpdateParametersInContext() {
    std::unique_ptr<System> system(periodicSystem(1, 40.0, Vec3(BOX_X, 3.0, 3.0)));
    BufferForce* force = new BufferForce(TABLE, CENTER, ATOMISTIC, BUFFER);
    system->addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions({Vec3(1.5, 1, 1)});
    force->setTable({2.0, 2.0, 2.0}); // a constant 2 kJ/mol/nm on two intervals of 3 nm
    force->updateParametersInContext(context);
    State state = context.getState(State::Forces | State::Energy);
    ASSERT_EQUAL_TOL(2.0, state.getForces()[0][0], 1e-15);
    ASSERT_EQUAL_TOL(-3.0, state.getPotentialEnergy(), 1e-15); // -integral_0^1.5 of 2
}

void testUpdateParametersInContextMovesTheLayers() {
    // A region resized during a run: the layers follow the new geometry in the Context.
    std::unique_ptr<System> system(periodicSystem(1, 40.0, Vec3(BOX_X, 3.0, 3.0)));
    BufferForce* force = new BufferForce({2.0, 2.0, 2.0}, CENTER, ATOMISTIC, BUFFER);
    system->addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions({Vec3(0.75, 1, 1)}); // outside the layers (1, 2) and (4, 5)
    ASSERT_EQUAL(0.0, context.getState(State::Forces).getForces()[0][0]);
    force->setSlabGeometry(CENTER, 4.0, BUFFER); // layers (0, 1) and (5, 6)
    force->updateParametersInContext(context);
    ASSERT_EQUAL_TOL(2.0, context.getState(State::Forces).getForces()[0][0], 1e-15);
}

void testCoreReachWidensEachLayerTowardsTheCentre() {
    // A reach of 0.4 nm: the layers become 0.6 < |x - 3| < 2, x in (1, 2.4) and (3.6, 5); the force is the
    // same interpolant there (one formula for every acting particle), exactly zero elsewhere.
    const vector<double> inside = {1.5, 2.1, 2.39, 3.61, 3.9, 4.5};
    const vector<double> outside = {0.5, 2.41, 3.0, 3.59, 5.2};
    vector<double> xs = inside;
    xs.insert(xs.end(), outside.begin(), outside.end());
    BufferForce* force = new BufferForce(TABLE, CENTER, ATOMISTIC, BUFFER);
    force->setCoreReach(0.4);
    vector<Vec3> positions = onALine(xs);
    ReferenceForceContext setup(force, positions, 40.0, Vec3(BOX_X, 3.0, 3.0));
    Context& context = *setup.context;
    State state = context.getState(State::Forces);
    for (size_t i = 0; i < inside.size(); i++) {
        double expectedForce, energy;
        expected(inside[i], expectedForce, energy);
        ASSERT_NEAR_SCALED(expectedForce, state.getForces()[i][0], 4.0, 1e-14); // as in the test above
    }
    for (size_t i = inside.size(); i < xs.size(); i++)
        ASSERT_EQUAL_VEC(Vec3(), state.getForces()[i], 0.0);
    // A reach past the half-width (1 nm) takes the whole core: x = 3 (the mid-plane itself is excluded
    // only where the distance is exactly 0) at 2.999 feels the table, and the MPC side still does not.
    force->setCoreReach(1.5);
    force->updateParametersInContext(context);
    positions[0] = Vec3(2.999, 1, 1);
    positions[1] = Vec3(0.5, 1, 1);
    positions[2] = Vec3(5.5, 1, 1);
    context.setPositions(positions);
    state = context.getState(State::Forces);
    double expectedForce, energy;
    expected(2.999, expectedForce, energy);
    ASSERT_NEAR_SCALED(expectedForce, state.getForces()[0][0], 4.0, 1e-14);
    ASSERT_EQUAL_VEC(Vec3(), state.getForces()[1], 0.0);
    ASSERT_EQUAL_VEC(Vec3(), state.getForces()[2], 0.0);
    bool refused = false;
    try {
        force->setCoreReach(-0.1);
    }
    catch (const OpenMMException&) {
        refused = true;
    }
    ASSERT(refused);
}

} // namespace

int main() {
    return runTests("TestBufferForce", [] {
        testForceIsTheInterpolantInsideTheLayersOnly();
        testEnergyIsMinusTheIntegralOfTheForce();
        testUpdateParametersInContext();
        testUpdateParametersInContextMovesTheLayers();
        testCoreReachWidensEachLayerTowardsTheCentre();
    });
}
