// BufferForce on OpenCL, where BufferForceImpl asks for the device kernel (CommonCalcBufferForceKernel),
// against BufferForce on the Reference platform (host code).
//
// Tolerances: the kernel computes in double (where the device has it) and OpenMM accumulates forces
// in 64-bit fixed point with 2^-32 kJ/mol/nm resolution: double precision, forces within 1e-9 of
// max|F| (the fixed point's 2.3e-10 absolute on |F| ~ 10..100) and the energy within 1e-9 relative;
// single precision (forces and energy summed in float) 1e-5 relative; mixed: the energy as double,
// the forces 1e-6 of max|F| (getState returns mixed precision's forces converted to float: 6e-8).
// With the net force removed the device's forces also lose the fixed-point mean's truncation: within
// three 2^-32 units of the host's (7e-10), inside the same tolerances. setRemoveNetForce on its own,
// in each precision, is checked as on the host (../BufferNetForceChecks.h, which states its tolerances).

#include "../BufferNetForceChecks.h"
#include "BufferForce.h"
#include "CommonBufferForceKernel.h"
#include "internal/ImplUtilities.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/System.h"
#include "openmm/VerletIntegrator.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/ForceImpl.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;

extern "C" void registerKernelFactories(); // OpenCLMPCKernelFactory.cpp

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
    std::printf("%-62s %s\n", what.c_str(), ok ? "ok" : "FAILED");
    failures += ok ? 0 : 1;
}

const double BOX[3] = {6.0, 4.0, 4.5};

System makeSystem(int n) {
    System system;
    system.setDefaultPeriodicBoxVectors(Vec3(BOX[0], 0, 0), Vec3(0, BOX[1], 0), Vec3(0, 0, BOX[2]));
    for (int i = 0; i < n; i++)
        system.addParticle(39.948);
    return system;
}

/** Forces and energy of ``force`` (taken over: the System deletes it) alone on ``platform``. */
State evaluate(Force* force, const std::vector<Vec3>& positions, const std::string& platform,
               const std::map<std::string, std::string>& properties) {
    System system = makeSystem((int) positions.size());
    system.addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(system, integrator, Platform::getPlatformByName(platform), properties);
    context.setPositions(positions);
    return context.getState(State::Forces | State::Energy);
}

void compare(const std::string& name, BufferForce& reference, const std::vector<Vec3>& positions) {
    State expected = evaluate(new BufferForce(reference), positions, "Reference", {});
    double maxForce = 0.0;
    int nonzero = 0;
    for (const Vec3& f : expected.getForces()) {
        maxForce = std::max(maxForce, std::sqrt(f.dot(f)));
        nonzero += f.dot(f) > 0.0 ? 1 : 0;
    }
    check(nonzero > 50 && nonzero < (int) positions.size(), name + ": some particles in the layer, not all");
    for (const char* precision : {"double", "single", "mixed"}) {
        State got = evaluate(new BufferForce(reference), positions, "OpenCL", {{"Precision", precision}});
        const std::string mode = precision;
        const double tolerance = mode == "single" ? 1e-5 : 1e-9, forceTolerance = mode == "mixed" ? 1e-6 : tolerance;
        double worst = 0.0;
        bool zeroWhereZero = true;
        for (size_t i = 0; i < positions.size(); i++) {
            const Vec3 d = got.getForces()[i] - expected.getForces()[i];
            worst = std::max(worst, std::sqrt(d.dot(d)));
            if (expected.getForces()[i].dot(expected.getForces()[i]) == 0.0 && got.getForces()[i].dot(got.getForces()[i]) != 0.0)
                zeroWhereZero = false;
        }
        const double u0 = expected.getPotentialEnergy(), u1 = got.getPotentialEnergy();
        char line[200];
        std::snprintf(line, sizeof(line), "%s, %s: max|dF| = %.2e of max|F|, dU = %.2e of |U|", name.c_str(), precision,
                      worst / maxForce, std::fabs(u1 - u0) / std::fabs(u0));
        check(worst <= forceTolerance * maxForce && std::fabs(u1 - u0) <= tolerance * std::fabs(u0) && zeroWhereZero, line);
    }
}

/** BufferNetForceChecks.h on the device, in each precision, on positions kept off the layer's surfaces. */
void checkNetForceRemoval(const std::string& name, const BufferForce& prototype) {
    const Vec3 box(BOX[0], BOX[1], BOX[2]);
    const std::vector<Vec3> positions = netforce::positionsOffTheSurfaces(prototype, box, 3000, 1e-3, 11);
    for (const char* precision : {"double", "single", "mixed"}) {
        const std::string mode = precision;
        // OpenMM's 2^-32 fixed point; the forces come back as floats in single and mixed precision,
        // and in double precision as doubles that hold the fixed-point values exactly (|F| < 2^21)
        const netforce::ForceArithmetic arithmetic = {std::ldexp(1.0, -32), mode == "double" ? 0.0 : std::ldexp(1.0, -24)};
        System system = makeSystem((int) positions.size());
        BufferForce* force = new BufferForce(prototype);
        system.addForce(force);
        VerletIntegrator integrator(0.001);
        Context context(system, integrator, Platform::getPlatformByName("OpenCL"), {{"Precision", precision}});
        context.setPositions(positions);
        const std::string what = name + ", " + mode + ", net force removed";
        try {
            const netforce::Removal removal = netforce::checkRemoval(context, *force, arithmetic);
            char line[240];
            std::snprintf(line, sizeof(line), "%s: n = %d, |F_net| = %.3g, max|sum F| = %.1e <= %.1e, "
                          "max|F - (F0 - F_net/n)| = %.1e <= %.1e", what.c_str(), removal.layerSize, removal.netForce,
                          removal.worstSum, removal.sumTolerance, removal.worstShift, removal.shiftTolerance);
            check(true, line);
        }
        catch (const std::exception& error) {
            check(false, what + ": " + error.what());
        }
    }
}

/** No particle in the layer: the device's mean kernel must leave every force at zero (no division by 0). */
void checkEmptyLayer() {
    System system = makeSystem(2);
    BufferForce* force = new BufferForce({1.0, 2.0, 3.0}, 2.5, 1.2, 0.8); // the layer: |x - 2.5| in (0.6, 1.4)
    system.addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(system, integrator, Platform::getPlatformByName("OpenCL"), {{"Precision", "double"}});
    context.setPositions({Vec3(2.5, 1, 1), Vec3(5.5, 2, 2)}); // the core and the far side
    std::string failure;
    try {
        netforce::checkEmptyLayer(context, *force);
    }
    catch (const std::exception& error) {
        failure = std::string(": ") + error.what();
    }
    check(failure.empty(), "empty layer, net force removed: all forces exactly zero" + failure);
}

} // namespace

int main() {
    const char* require = std::getenv("OPENMM_MPC_REQUIRE_OPENCL");
    const bool required = require != nullptr && std::string(require) != "" && std::string(require) != "0";
    try {
        Platform::loadPluginsFromDirectory(Platform::getDefaultPluginsDirectory());
        registerKernelFactories();
        System probe = makeSystem(1);
        VerletIntegrator integrator(0.001);
        Context context(probe, integrator, Platform::getPlatformByName("OpenCL"));
    }
    catch (const std::exception& error) {
        std::printf("OpenCL kernel tests %s: no OpenCL device (%s)\n", required ? "FAILED" : "skipped", error.what());
        return required ? 1 : 0;
    }
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::vector<Vec3> positions(3000);
    for (Vec3& r : positions) // some outside the box (unwrapped), all exactly representable in float
        r = Vec3((float) ((1.4 * uniform(rng) - 0.2) * BOX[0]), (float) (uniform(rng) * BOX[1]), (float) (uniform(rng) * BOX[2]));
    std::vector<double> table(61);
    for (size_t k = 0; k < table.size(); k++)
        table[k] = 40.0 * std::sin(0.3 * k) + 5.0;
    BufferForce slab(table, 2.5, 1.2, 0.8);
    compare("slab", slab, positions);
    BufferForce sphere(table, 0.0, 0.0, 0.0);
    sphere.setSphereGeometry(3.0, 2.0, 2.2, 0.9, 0.6);
    compare("sphere", sphere, positions);
    slab.setMotionCorrection(0.4, 0.05, -0.02, 0.03);
    compare("slab, motion correction", slab, positions);
    sphere.setMotionCorrection(0.4, 0.05, -0.02, 0.03);
    compare("sphere, motion correction", sphere, positions);
    std::vector<double> field(table.size()); // a correction field of its own, unlike the table
    for (size_t k = 0; k < field.size(); k++)
        field[k] = 25.0 * std::cos(0.17 * k) - 8.0;
    slab.setMotionCorrectionTable(field);
    compare("slab, motion correction with its own table", slab, positions);
    sphere.setMotionCorrectionTable(field);
    compare("sphere, motion correction with its own table", sphere, positions);
    slab.setCoreReach(0.3);
    compare("slab, reaching into the core, motion correction with its own table", slab, positions);
    sphere.setCoreReach(0.4);
    compare("sphere, reaching into the core, motion correction with its own table", sphere, positions);
    slab.setCoreReach(0.0);
    sphere.setCoreReach(0.0);
    slab.setMotionCorrectionTable({});
    sphere.setMotionCorrectionTable({});
    slab.setMotionCorrection(0.0, 0.0, 0.0, 0.0);
    sphere.setMotionCorrection(0.0, 0.0, 0.0, 0.0);
    slab.setRemoveNetForce(true);
    compare("slab, net force removed", slab, positions);
    sphere.setRemoveNetForce(true);
    compare("sphere, net force removed", sphere, positions);
    checkNetForceRemoval("slab", slab);
    checkNetForceRemoval("sphere", sphere);
    checkEmptyLayer();
    std::printf("\n%s\n", failures == 0 ? "ALL OPENCL KERNEL TESTS PASSED" : "OPENCL KERNEL TESTS FAILED");
    return failures == 0 ? 0 : 1;
}
