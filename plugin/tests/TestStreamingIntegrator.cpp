// MPCStreamingIntegrator in C++ alone (no Python): with every particle forced it is VerletIntegrator
// bit for bit on the Reference platform; streaming a pure-MPC box (no force anywhere) it equals
// VerletIntegrator to rounding and reports no violations; the XML proxy is registered by the library.

#include "MPCCollisionForce.h"
#include "MPCStreamingIntegrator.h"
#include "WeightedLJForce.h"
#include "BufferForce.h"
#include "TestUtilities.h"
#include "openmm/Context.h"
#include "openmm/HarmonicBondForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include "openmm/serialization/XmlSerializer.h"
#include <memory>
#include <sstream>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

static const Vec3 BOX(4.9, 2.1, 2.1);

static System* coupledSystem(int n) {
    System* system = periodicSystem(n, 39.948, BOX);
    WeightedLJForce* lj = new WeightedLJForce(0.34, 0.997, 0.85, 0.05);
    lj->setCapDistance(0.272);
    lj->setSlabGeometry(2.45, 0.7, 0.7);
    system->addForce(lj);
    BufferForce* buffer = new BufferForce(vector<double>(71, 2.0), 2.45, 0.7, 0.7);
    system->addForce(buffer);
    MPCCollisionForce* collision = new MPCCollisionForce(0.7, 10, 2.2, 5);
    collision->setSlabGeometry(2.45, 0.7, 0.7);
    collision->setThermostat(true, 150.0);
    collision->setOption("thermostat.buffer_cells", true);
    collision->setThermostatPasses(2);
    system->addForce(collision);
    return system;
}

static void initialState(int n, vector<Vec3>& x, vector<Vec3>& v) {
    // A jittered lattice (no LJ overlaps) and Maxwell velocities at 150 K.
    std::mt19937 rng(3);
    std::normal_distribution<double> gauss(0.0, std::sqrt(0.0083144626 * 150.0 / 39.948));
    std::uniform_real_distribution<double> jitter(-0.02, 0.02);
    int side[3] = {14, 6, 6};
    for (int i = 0; i < n; i++) {
        int a = i % side[0], b = (i / side[0]) % side[1], c = i / (side[0] * side[1]);
        x.push_back(Vec3((a + 0.5) * BOX[0] / side[0] + jitter(rng), (b + 0.5) * BOX[1] / side[1] + jitter(rng),
                         (c + 0.5) * BOX[2] / (n / (side[0] * side[1])) + jitter(rng)));
        v.push_back(Vec3(gauss(rng), gauss(rng), gauss(rng)));
    }
}

static State runFor(System& system, Integrator& integrator, int calls, int steps) {
    vector<Vec3> x, v;
    initialState(system.getNumParticles(), x, v);
    Context context(system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions(x);
    context.setVelocities(v);
    for (int k = 0; k < calls; k++)
        integrator.step(steps);
    return context.getState(State::Positions | State::Velocities);
}

static void testEveryParticleForcedIsVerlet() {
    const int n = 14 * 6 * 6;
    std::unique_ptr<System> system(coupledSystem(n));
    MPCStreamingIntegrator streaming(0.005);
    streaming.setReachMargin(100.0); // longer than the box: every particle is forced
    VerletIntegrator verlet(0.005);
    State a = runFor(*system, streaming, 4, 17), b = runFor(*system, verlet, 4, 17);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            ASSERT_EQUAL(a.getPositions()[i][k], b.getPositions()[i][k]);
            ASSERT_EQUAL(a.getVelocities()[i][k], b.getVelocities()[i][k]);
        }
}

static void testStreamingEqualsVerletToRounding() {
    // 68 steps, 6 collisions, 12 passes, with most particles streamed: rounding only (docs/theory.md §11),
    // 1e-16 relative a step and LJ chaos over 0.34 ps: far below 1e-10 nm.
    const int n = 14 * 6 * 6;
    std::unique_ptr<System> system(coupledSystem(n));
    MPCStreamingIntegrator streaming(0.005);
    streaming.setDebugChecks(true);
    VerletIntegrator verlet(0.005);
    vector<Vec3> x, v;
    initialState(n, x, v);
    Context context(*system, streaming, Platform::getPlatformByName("Reference"));
    context.setPositions(x);
    context.setVelocities(v);
    for (int k = 0; k < 4; k++)
        streaming.step(17);
    State a = context.getState(State::Positions | State::Velocities);
    ASSERT(streaming.usesStreaming());
    ASSERT(streaming.getNumActiveParticles() < n);
    ASSERT_EQUAL(0, (int) streaming.getNumViolations());
    State b = runFor(*system, verlet, 4, 17);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            ASSERT_NEAR_SCALED(b.getPositions()[i][k], a.getPositions()[i][k], 1.0, 1e-10);
}

static void testSerialization() {
    MPCStreamingIntegrator integrator(0.004);
    integrator.setReachMargin(0.02);
    integrator.setMomentumRemoval(true);
    std::stringstream buffer;
    XmlSerializer::serialize<Integrator>(&integrator, "Integrator", buffer);
    std::unique_ptr<Integrator> copy(XmlSerializer::deserialize<Integrator>(buffer));
    MPCStreamingIntegrator& restored = dynamic_cast<MPCStreamingIntegrator&>(*copy);
    ASSERT_EQUAL(0.004, restored.getStepSize());
    ASSERT_EQUAL(0.02, restored.getReachMargin());
    ASSERT(restored.getMomentumRemoval());
    ASSERT(!restored.getDebugChecks());
    ASSERT(!restored.hasSoluteSystem());
}

static void testSoluteSystemSerialization() {
    // The solute System (two bonded particles) and its Context particles survive the XML round trip;
    // particles that are not one distinct index per particle are refused.
    System solute;
    solute.addParticle(39.948);
    solute.addParticle(39.948);
    HarmonicBondForce* bond = new HarmonicBondForce();
    bond->addBond(0, 1, 0.38, 1000.0);
    solute.addForce(bond);
    MPCStreamingIntegrator integrator(0.004);
    integrator.setForeignForcesOnSolute(true);
    integrator.setSoluteSystem(solute, {7, 3});
    std::stringstream buffer;
    XmlSerializer::serialize<Integrator>(&integrator, "Integrator", buffer);
    std::unique_ptr<Integrator> copy(XmlSerializer::deserialize<Integrator>(buffer));
    MPCStreamingIntegrator& restored = dynamic_cast<MPCStreamingIntegrator&>(*copy);
    ASSERT(restored.hasSoluteSystem() && restored.getForeignForcesOnSolute());
    ASSERT_EQUAL(2, (int) restored.getSoluteSystemParticles().size());
    ASSERT_EQUAL(7, restored.getSoluteSystemParticles()[0]);
    ASSERT_EQUAL(3, restored.getSoluteSystemParticles()[1]);
    ASSERT_EQUAL(1, restored.getSoluteSystem().getNumForces());
    int i, j;
    double length, k;
    dynamic_cast<const HarmonicBondForce&>(restored.getSoluteSystem().getForce(0)).getBondParameters(0, i, j, length, k);
    ASSERT_EQUAL(0.38, length);
    ASSERT_EQUAL(1000.0, k);
    for (const std::vector<int>& wrong : {std::vector<int>{1}, std::vector<int>{2, 2}, std::vector<int>{-1, 0}}) {
        bool thrown = false;
        try {
            integrator.setSoluteSystem(solute, wrong);
        }
        catch (const OpenMMException&) {
            thrown = true;
        }
        ASSERT(thrown);
    }
}

int main() {
    return runTests("TestStreamingIntegrator", [] {
        testEveryParticleForcedIsVerlet();
        testStreamingEqualsVerletToRounding();
        testSerialization();
        testSoluteSystemSerialization();
    });
}
