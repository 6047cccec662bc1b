// BufferForce::setRemoveNetForce on the Reference platform, where BufferForceImpl's host code computes
// the force (the CPU platform runs the same host code; OpenCL's device kernel is checked alike in
// opencl/TestOpenCLBufferForce.cpp): the layer's mean force is subtracted from each of its particles,
// so the forces sum to zero; particles outside the layer feel nothing; the energy stays the table's.
// The checks and their tolerances are in BufferNetForceChecks.h (XML: TestSerialization.cpp).

#include "BufferForce.h"
#include "BufferNetForceChecks.h"
#include "TestUtilities.h"
#include "openmm/Context.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include <cmath>
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

// The host sums doubles and returns them as they are: no fixed point, no rounding on the way out.
const netforce::ForceArithmetic HOST = {0.0, 0.0};
const Vec3 BOX(6.0, 4.0, 4.5);

/** 61 nodes, uneven and offset from zero, so that a layer's forces do not cancel. */
vector<double> unevenTable() {
    vector<double> table(61);
    for (size_t k = 0; k < table.size(); k++)
        table[k] = 40.0 * std::sin(0.3 * k) + 5.0;
    return table;
}

netforce::Removal checkOnReference(BufferForce* force, int particles) {
    std::unique_ptr<System> system(periodicSystem(particles, 39.948, BOX));
    system->addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions(netforce::positionsOffTheSurfaces(*force, BOX, particles, 1e-3, 11));
    return netforce::checkRemoval(context, *force, HOST);
}

void testFlagIsOffByDefaultAndSetsBothWays() {
    BufferForce force({1.0, 2.0}, 3.0, 2.0, 1.0);
    ASSERT_EQUAL(false, force.getRemoveNetForce());
    force.setRemoveNetForce(true);
    ASSERT_EQUAL(true, force.getRemoveNetForce());
    force.setRemoveNetForce(false);
    ASSERT_EQUAL(false, force.getRemoveNetForce());
}

void testTwoParticlesByHand() {
    // Slab layers (1, 2) and (4, 5) of x in a 6 nm box, the table of TestBufferForce.cpp: F(1.5) = 0.5 and
    // F(4.5) = -1.25 kJ/mol/nm, their mean -0.375; with removal +0.875 and -0.875. Every one of these is
    // a binary fraction the arithmetic holds exactly, hence the exact comparisons. x = 3 is outside.
    std::unique_ptr<System> system(periodicSystem(3, 40.0, Vec3(6.0, 3.0, 3.0)));
    BufferForce* force = new BufferForce({0.5, -1.0, 2.0, 3.0, -4.0, 1.5, 0.25}, 3.0, 2.0, 1.0);
    system->addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions({Vec3(1.5, 0.5, 1.0), Vec3(4.5, 2.0, 0.25), Vec3(3.0, 1.0, 1.0)});
    const State plain = netforce::forcesWithRemoval(context, *force, false);
    ASSERT_EQUAL_VEC(Vec3(0.5, 0, 0), plain.getForces()[0], 0.0);
    ASSERT_EQUAL_VEC(Vec3(-1.25, 0, 0), plain.getForces()[1], 0.0);
    const State removed = netforce::forcesWithRemoval(context, *force, true);
    ASSERT_EQUAL_VEC(Vec3(0.875, 0, 0), removed.getForces()[0], 0.0);
    ASSERT_EQUAL_VEC(Vec3(-0.875, 0, 0), removed.getForces()[1], 0.0);
    ASSERT_EQUAL_VEC(Vec3(), removed.getForces()[2], 0.0);
    ASSERT_EQUAL(plain.getPotentialEnergy(), removed.getPotentialEnergy());
}

void testSlab() {
    BufferForce* force = new BufferForce(unevenTable(), 2.5, 1.2, 0.8);
    const netforce::Removal removal = checkOnReference(force, 3000);
    // x in (1.1, 1.9) and (3.1, 3.9) nm; 3000 particles over 1.4 Lx = 8.4 nm of x: ~600 in the layer
    ASSERT(removal.layerSize > 450 && removal.layerSize < 750);
}

void testSphere() {
    BufferForce* force = new BufferForce(unevenTable(), 0.0, 0.0, 0.0);
    force->setSphereGeometry(3.0, 2.0, 2.2, 0.9, 0.6); // the shell 0.9 < r < 1.5 nm: 11.1 nm^3
    const netforce::Removal removal = checkOnReference(force, 3000);
    ASSERT(removal.layerSize > 150 && removal.layerSize < 300); // 3000 / (1.4 x 108 nm^3) x 11.1 nm^3: ~220
}

void testEmptyLayer() {
    std::unique_ptr<System> system(periodicSystem(2, 40.0, BOX));
    BufferForce* force = new BufferForce(unevenTable(), 2.5, 1.2, 0.8); // the layer: |x - 2.5| in (0.6, 1.4)
    system->addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions({Vec3(2.5, 1, 1), Vec3(5.5, 2, 2)}); // the core and the far side
    netforce::checkEmptyLayer(context, *force);
}

} // namespace

int main() {
    return runTests("TestBufferNetForce", [] {
        testFlagIsOffByDefaultAndSetsBothWays();
        testTwoParticlesByHand();
        testSlab();
        testSphere();
        testEmptyLayer();
    });
}
