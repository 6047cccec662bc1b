#ifndef OPENMM_MPC_BUFFER_NET_FORCE_CHECKS_H_
#define OPENMM_MPC_BUFFER_NET_FORCE_CHECKS_H_

// BufferForce::setRemoveNetForce, checked alike on the host (TestBufferNetForce.cpp, Reference) and on
// the device (opencl/TestOpenCLBufferForce.cpp): in one Context the flag is switched on and off with
// updateParametersInContext, and the forces with it on are compared with those without it.
//
// Tolerances (kJ/mol/nm, per Cartesian component), with n the layer's particle count, F the largest
// component of the force without removal, u = 2^-53 (double), and the two terms of ForceArithmetic:
// q, the force buffer's unit (2^-32: OpenMM's fixed point on a device; 0 on the host, which sums
// doubles), and r, the relative rounding of the forces getState returns (2^-24 where they come back
// as floats: single and mixed precision; 0 where the fixed point converts to double exactly, or the
// host returns its own doubles).
//   Sum of the forces with removal:  (n - 1) q + 2 n r F + 4 n^2 u F.
//     Device: the kernel sums the n fixed-point forces S exactly and subtracts the truncated quotient
//     S / n from each, which leaves S mod n units, at most n - 1; each returned float rounds once
//     (|F_i - mean| <= 2F). Host: its double sum of n terms errs by at most (n - 1) u n F, the mean's
//     two roundings (1/n, then the product) move n x mean by 2 u |F_net| <= 2 n u F, the n
//     subtractions round by 2 u F each, and this test's own sum of n terms of at most 2F errs by
//     (n - 1) u 2 n F: 3 n^2 u F + 4 n u F <= 4 n^2 u F.
//   Each layer particle against F_i - F_net / n:  q + 5 r F + (2 n + 6) u F.
//     The device's quotient truncates (under one unit); the returned floats of F_i and of F_i - mean
//     round by at most r F and 2 r F, and this test's mean of the n returned floats by r F; the host's
//     mean and this test's mean each err by at most (n + 1) u F, the two subtractions by 2 u F each.
// Particles outside the layer feel nothing (exactly zero, with or without removal), the energy is the
// table's (the same evaluation, bit for bit), and switching the flag off again restores the forces
// without removal exactly. Positions are kept 1e-3 nm from the layer's surfaces, so that which
// particles are in it does not depend on the platform's precision (float positions round by ~1e-6 nm).

#include "BufferForce.h"
#include "TestUtilities.h"
#include "openmm/Context.h"
#include "openmm/State.h"
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace OpenMMMPC {
namespace netforce {

using OpenMM::throwException; // what the ASSERT macros of OpenMM call

struct ForceArithmetic {
    double fixedPoint; ///< q: the force buffer's unit, kJ/mol/nm (0 where forces are summed in double)
    double returned;   ///< r: relative rounding of the forces getState returns (0 where they are exact)
};

/** What checkRemoval measured: the layer's size, the net force removed and the worst residuals. */
struct Removal {
    int layerSize = 0;
    double netForce = 0.0, worstSum = 0.0, sumTolerance = 0.0, worstShift = 0.0, shiftTolerance = 0.0;
};

/** How far r lies beyond the layer's inner surface (|x - c| - w_a / 2, or |r - c| - R), minimum image. */
inline double layerDepth(const BufferForce& force, const OpenMM::Vec3& r, const OpenMM::Vec3& box) {
    const std::vector<double> center = force.getSphereCenter();
    double d[3];
    for (int k = 0; k < 3; k++) {
        d[k] = r[k] - center[k];
        d[k] -= box[k] * std::nearbyint(d[k] / box[k]);
    }
    if (force.usesSphereGeometry())
        return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - force.getAtomisticRadius();
    return std::fabs(d[0]) - 0.5 * force.getAtomisticWidth();
}

inline bool inLayer(const BufferForce& force, const OpenMM::Vec3& r, const OpenMM::Vec3& box) {
    const double depth = layerDepth(force, r, box);
    return depth > 0.0 && depth < force.getBufferWidth();
}

/** n positions, x over [-0.2, 1.2] Lx (some unwrapped), exact in float, none within margin of a surface. */
inline std::vector<OpenMM::Vec3> positionsOffTheSurfaces(const BufferForce& force, const OpenMM::Vec3& box, int n,
                                                         double margin, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::vector<OpenMM::Vec3> positions;
    while ((int) positions.size() < n) {
        const OpenMM::Vec3 r((float) ((1.4 * uniform(rng) - 0.2) * box[0]), (float) (uniform(rng) * box[1]),
                             (float) (uniform(rng) * box[2]));
        const double depth = layerDepth(force, r, box);
        if (std::fabs(depth) > margin && std::fabs(depth - force.getBufferWidth()) > margin)
            positions.push_back(r);
    }
    return positions;
}

inline OpenMM::State forcesWithRemoval(OpenMM::Context& context, BufferForce& force, bool remove) {
    force.setRemoveNetForce(remove);
    force.updateParametersInContext(context);
    return context.getState(OpenMM::State::Forces | OpenMM::State::Energy);
}

/** The checks above on ``force``, already in ``context`` (whose positions are set); throws on a failure. */
inline Removal checkRemoval(OpenMM::Context& context, BufferForce& force, const ForceArithmetic& arithmetic) {
    const OpenMM::State plainState = forcesWithRemoval(context, force, false);
    const OpenMM::State removedState = forcesWithRemoval(context, force, true);
    const std::vector<OpenMM::Vec3>& plain = plainState.getForces();
    const std::vector<OpenMM::Vec3>& removed = removedState.getForces();
    const std::vector<OpenMM::Vec3> positions = context.getState(OpenMM::State::Positions).getPositions();
    OpenMM::Vec3 a, b, c;
    context.getState(0).getPeriodicBoxVectors(a, b, c);
    const OpenMM::Vec3 box(a[0], b[1], c[2]);
    std::vector<bool> layer(positions.size());
    Removal result;
    OpenMM::Vec3 net, sum;
    double largest = 0.0;
    for (size_t i = 0; i < positions.size(); i++) {
        layer[i] = inLayer(force, positions[i], box);
        result.layerSize += layer[i] ? 1 : 0;
        net += plain[i];
        sum += removed[i];
        for (int k = 0; k < 3; k++)
            largest = std::max(largest, std::fabs(plain[i][k]));
    }
    const double n = result.layerSize, u = std::ldexp(1.0, -53), q = arithmetic.fixedPoint, r = arithmetic.returned;
    ASSERT(result.layerSize > 0);
    result.sumTolerance = (n - 1) * q + 2 * n * r * largest + 4 * n * n * u * largest;
    result.shiftTolerance = q + 5 * r * largest + (2 * n + 6) * u * largest;
    result.netForce = std::sqrt(net.dot(net));
    // a net force well above what the removal may leave, so that the test tells removal from none
    ASSERT(result.netForce > 1000 * result.sumTolerance);
    for (int k = 0; k < 3; k++)
        result.worstSum = std::max(result.worstSum, std::fabs(sum[k]));
    ASSERT_NEAR_SCALED(0.0, result.worstSum, 1.0, result.sumTolerance);
    const OpenMM::Vec3 mean = net / n;
    for (size_t i = 0; i < positions.size(); i++) {
        if (!layer[i]) {
            ASSERT_EQUAL_VEC(OpenMM::Vec3(), plain[i], 0.0);
            ASSERT_EQUAL_VEC(OpenMM::Vec3(), removed[i], 0.0);
            continue;
        }
        const OpenMM::Vec3 expected = plain[i] - mean;
        for (int k = 0; k < 3; k++)
            result.worstShift = std::max(result.worstShift, std::fabs(removed[i][k] - expected[k]));
    }
    ASSERT_NEAR_SCALED(0.0, result.worstShift, 1.0, result.shiftTolerance);
    ASSERT_EQUAL(plainState.getPotentialEnergy(), removedState.getPotentialEnergy());
    const std::vector<OpenMM::Vec3> again = forcesWithRemoval(context, force, false).getForces();
    for (size_t i = 0; i < positions.size(); i++)
        ASSERT_EQUAL_VEC(plain[i], again[i], 0.0);
    return result;
}

/** With removal on and no particle in the layer, nothing divides by the empty layer: all forces stay 0. */
inline void checkEmptyLayer(OpenMM::Context& context, BufferForce& force) {
    const std::vector<OpenMM::Vec3> forces = forcesWithRemoval(context, force, true).getForces();
    for (const OpenMM::Vec3& f : forces)
        ASSERT_EQUAL_VEC(OpenMM::Vec3(), f, 0.0);
}

} // namespace netforce
} // namespace OpenMMMPC

#endif
