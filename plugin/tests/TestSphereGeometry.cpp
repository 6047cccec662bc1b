// The sphere region beside the slab: w(r) of RegionWeight.h at known r (periodic images included),
// and the radial BufferForce (the table interpolant along r-hat in the shell only, -dU/dr = F, U
// continuous), also when it reaches into the core. Its XML round trip is in TestSerialization.cpp.

#include "BufferForce.h"
#include "TestUtilities.h"
#include "internal/RegionWeight.h"
#include "openmm/Context.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

// Cubic box of 4 nm, sphere of R = 0.5 nm at (1, 1.5, 2) with a 1 nm shell: w = 1/2 at r = 1 nm.
const double BOX[3] = {4.0, 4.0, 4.0}, CENTER[3] = {1.0, 1.5, 2.0}, RADIUS = 0.5, SHELL = 1.0;
// F(r) at the nodes r = 0, 0.5, 1, 1.5, 2 nm (spacing h = L/2 / 4 = 0.5 nm)
const vector<double> TABLE = {7.0, -1.0, 2.0, 3.0, -4.0};

/** A point at distance r from the centre along the unit vector u, wrapped into the box. */
Vec3 at(double r, const Vec3& u) {
    Vec3 p;
    for (int k = 0; k < 3; k++) {
        p[k] = CENTER[k] + r * u[k];
        p[k] -= BOX[k] * std::floor(p[k] / BOX[k]);
    }
    return p;
}

/** Points at each of ``radii`` along u. */
vector<Vec3> along(const vector<double>& radii, const Vec3& u) {
    vector<Vec3> positions;
    for (double r : radii)
        positions.push_back(at(r, u));
    return positions;
}

void testWeightAtKnownRadii() {
    const RegionGeometry sphere = RegionGeometry::ball(CENTER, RADIUS, SHELL);
    const Vec3 u = Vec3(1.0, -2.0, 2.0) / 3.0; // a unit vector off the axes
    const double expected[][2] = {{0.0, 1.0}, {0.3, 1.0}, {0.5 + 0.5, 0.5}, {0.5 + 1.0 / 3.0, 0.75}, {1.5, 0.0}, {1.9, 0.0}};
    for (const auto& e : expected) {
        const Vec3 p = at(e[0], u); // wrapped: the -y side lies across y = 0, through a periodic image
        const double r[3] = {p[0], p[1], p[2]};
        // (r - R)/b is rounded to a few ulp and |dw/dxi| <= pi/2: 1e-15 is above that
        ASSERT_NEAR_SCALED(e[1], sphere.weight(r, BOX), 1.0, 1e-15);
        ASSERT_NEAR_SCALED(e[0], sphere.distance(r, BOX), 1.0, 1e-15);
    }
    const double image[3] = {CENTER[0] + BOX[0] - 1.0, CENTER[1], CENTER[2]}; // r = 1 nm through the x face
    ASSERT_NEAR_SCALED(0.5, sphere.weight(image, BOX), 1.0, 1e-15);
    ASSERT(sphere.inBuffer(image, BOX));
    const double core[3] = {CENTER[0], CENTER[1], CENTER[2] + 0.2};
    ASSERT(!sphere.inBuffer(core, BOX));
}

/** The interpolant of TABLE at r and minus its integral from 0, computed here from the table alone. */
void expected(double r, double& force, double& energy) {
    const double h = 0.5, scaled = r / h;
    const int node = std::min((int) std::floor(scaled), (int) TABLE.size() - 2);
    const double t = scaled - node, f0 = TABLE[node], f1 = TABLE[node + 1];
    force = f0 + t * (f1 - f0);
    double integral = 0.0;
    for (int k = 0; k < node; k++)
        integral += 0.5 * (TABLE[k] + TABLE[k + 1]) * h;
    energy = -(integral + h * (t * f0 + 0.5 * t * t * (f1 - f0)));
}

void testRadialBufferForce() {
    BufferForce* force = new BufferForce(TABLE, 0.0, 0.0, 0.0);
    force->setSphereGeometry(CENTER[0], CENTER[1], CENTER[2], RADIUS, SHELL);
    const vector<double> radii = {0.1, 0.4, 0.6, 0.8, 1.0, 1.3, 1.49, 1.6, 1.9};
    const Vec3 u = Vec3(-2.0, 1.0, 2.0) / 3.0;
    const vector<Vec3> positions = along(radii, u);
    ReferenceForceContext setup(force, positions, 39.948, Vec3(BOX[0], BOX[1], BOX[2]));
    Context& context = *setup.context;
    const State state = context.getState(State::Forces | State::Energy);
    double totalEnergy = 0.0;
    for (size_t i = 0; i < radii.size(); i++) {
        const double q = std::min(std::max(radii[i], RADIUS), RADIUS + SHELL); // U is constant beyond the shell
        double f, e;
        expected(q, f, e);
        totalEnergy += e;
        const bool inShell = radii[i] > RADIUS && radii[i] < RADIUS + SHELL;
        for (int k = 0; k < 3; k++) // along r-hat inside the shell, exactly zero outside; 1e-12 of |F|max
            ASSERT_NEAR_SCALED(inShell ? f * u[k] : 0.0, state.getForces()[i][k], 7.0, 1e-12);
    }
    ASSERT_NEAR_SCALED(totalEnergy, state.getPotentialEnergy(), 7.0, 1e-12);
    // -dU/dr = F by central differences of one particle's energy at r = 0.8 and 1.3 nm: U is quadratic
    // within an interval, so the difference is exact up to rounding (1e-7 of the force scale at dr = 1e-4).
    for (double r : {0.8, 1.3}) {
        const double dr = 1e-4;
        vector<Vec3> moved(positions);
        moved[0] = at(r + dr, u);
        context.setPositions(moved);
        const double up = context.getState(State::Energy).getPotentialEnergy();
        moved[0] = at(r - dr, u);
        context.setPositions(moved);
        const double down = context.getState(State::Energy).getPotentialEnergy();
        double f, e;
        expected(r, f, e);
        ASSERT_NEAR_SCALED(f, -(up - down) / (2 * dr), 7.0, 1e-7);
    }
    // Continuity: across the shell's inner and outer edges the energy changes by O(dr).
    for (double edge : {RADIUS, RADIUS + SHELL}) {
        vector<Vec3> moved(positions);
        moved[0] = at(edge - 1e-9, u);
        context.setPositions(moved);
        const double below = context.getState(State::Energy).getPotentialEnergy();
        moved[0] = at(edge + 1e-9, u);
        context.setPositions(moved);
        ASSERT_NEAR_SCALED(below, context.getState(State::Energy).getPotentialEnergy(), 7.0, 1e-7);
    }
}

void testCoreReach() {
    // A reach of 0.3 nm: the force acts for 0.2 < r < 1.5 and the energy clamps r to [0.2, 1.5], so it
    // stays continuous at the new inner edge; a reach past R (0.8 nm) takes the core down to r > 0.
    BufferForce* force = new BufferForce(TABLE, 0.0, 0.0, 0.0);
    force->setSphereGeometry(CENTER[0], CENTER[1], CENTER[2], RADIUS, SHELL);
    force->setCoreReach(0.3);
    const vector<double> radii = {0.1, 0.19, 0.21, 0.35, 0.49, 0.6, 1.3, 1.6};
    const Vec3 u = Vec3(2.0, 2.0, -1.0) / 3.0;
    const vector<Vec3> positions = along(radii, u);
    ReferenceForceContext setup(force, positions, 39.948, Vec3(BOX[0], BOX[1], BOX[2]));
    Context& context = *setup.context;
    State state = context.getState(State::Forces | State::Energy);
    double totalEnergy = 0.0;
    for (size_t i = 0; i < radii.size(); i++) {
        double f, e;
        expected(std::min(std::max(radii[i], 0.2), RADIUS + SHELL), f, e);
        totalEnergy += e;
        const bool acts = radii[i] > 0.2 && radii[i] < RADIUS + SHELL;
        for (int k = 0; k < 3; k++) // tolerances as in testRadialBufferForce
            ASSERT_NEAR_SCALED(acts ? f * u[k] : 0.0, state.getForces()[i][k], 7.0, 1e-12);
    }
    ASSERT_NEAR_SCALED(totalEnergy, state.getPotentialEnergy(), 7.0, 1e-12);
    vector<Vec3> moved(positions);
    moved[0] = at(0.2 - 1e-9, u);
    context.setPositions(moved);
    const double below = context.getState(State::Energy).getPotentialEnergy();
    moved[0] = at(0.2 + 1e-9, u);
    context.setPositions(moved);
    ASSERT_NEAR_SCALED(below, context.getState(State::Energy).getPotentialEnergy(), 7.0, 1e-7);
    force->setCoreReach(0.8);
    force->updateParametersInContext(context);
    context.setPositions(positions);
    state = context.getState(State::Forces);
    double f, e;
    expected(0.1, f, e);
    for (int k = 0; k < 3; k++)
        ASSERT_NEAR_SCALED(f * u[k], state.getForces()[0][k], 7.0, 1e-12);
}

} // namespace

int main() {
    return runTests("TestSphereGeometry", [] {
        testWeightAtKnownRadii();
        testRadialBufferForce();
        testCoreReach();
    });
}
