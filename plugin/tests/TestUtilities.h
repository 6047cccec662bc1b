#ifndef OPENMM_MPC_TEST_UTILITIES_H_
#define OPENMM_MPC_TEST_UTILITIES_H_

// What the plugin's C++ tests share: OpenMM's assertions, a relative tolerance check, a periodic system.

#include "openmm/System.h"
#include "openmm/Vec3.h"
#include "openmm/internal/AssertionUtilities.h"
#include <cmath>
#include <exception>
#include <iostream>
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
