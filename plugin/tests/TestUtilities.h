#ifndef OPENMM_MPC_TEST_UTILITIES_H_
#define OPENMM_MPC_TEST_UTILITIES_H_

// What the plugin's C++ tests share: OpenMM's assertions, a relative tolerance check, a periodic system,
// one force in a Reference Context.

#include "openmm/Context.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/VerletIntegrator.h"
#include "openmm/Vec3.h"
#include "openmm/internal/AssertionUtilities.h"
#include <cmath>
#include <exception>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

/** |found - expected| <= tol * scale, with the scale the caller states (e.g. the rms of a force). */
#define ASSERT_NEAR_SCALED(expected, found, scale, tol)                                                        \
    {                                                                                                         \
        if (!(std::fabs((expected) - (found)) <= (tol) * (scale))) {                                          \
            std::stringstream details;                                                                        \
            details << "Expected " << (expected) << ", found " << (found) << " (tolerance " << (tol) << " x " \
                    << (scale) << ")";                                                                        \
            OpenMM::throwException(__FILE__, __LINE__, details.str());                                        \
        }                                                                                                     \
    }

/** A system of n particles of the given mass in a rectangular periodic box. */
inline OpenMM::System* periodicSystem(int n, double mass, const OpenMM::Vec3& box) {
    OpenMM::System* system = new OpenMM::System();
    system->setDefaultPeriodicBoxVectors(OpenMM::Vec3(box[0], 0, 0), OpenMM::Vec3(0, box[1], 0), OpenMM::Vec3(0, 0, box[2]));
    for (int i = 0; i < n; i++)
        system->addParticle(mass);
    return system;
}

/** One force (the System takes it) on particles of the given mass at ``positions``, in a Reference Context. */
struct ReferenceForceContext {
    ReferenceForceContext(OpenMM::Force* force, const std::vector<OpenMM::Vec3>& positions, double mass,
                          const OpenMM::Vec3& box)
        : system(periodicSystem((int) positions.size(), mass, box)), integrator(0.001) {
        system->addForce(force);
        context.reset(new OpenMM::Context(*system, integrator, OpenMM::Platform::getPlatformByName("Reference")));
        context->setPositions(positions);
    }
    std::unique_ptr<OpenMM::System> system;
    OpenMM::VerletIntegrator integrator;
    std::unique_ptr<OpenMM::Context> context;
};

/** Runs the tests of one file, prints "Done" (as OpenMM's tests do) and returns the exit status. */
template <class F>
int runTests(const char* name, F tests) {
    try {
        tests();
    }
    catch (const std::exception& e) {
        std::cout << name << ": FAILED: " << e.what() << std::endl;
        return 1;
    }
    std::cout << name << ": Done" << std::endl;
    return 0;
}

#endif
