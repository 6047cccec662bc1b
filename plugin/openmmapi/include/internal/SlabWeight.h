#ifndef OPENMM_MPC_SLAB_WEIGHT_H_
#define OPENMM_MPC_SLAB_WEIGHT_H_

// The slab switching function of openmm_mpc/geometry.py (SlabGeometry with CosSquaredSwitching),
// written operation for operation like the NumPy code so that both round alike.

#include <cmath>

namespace OpenMMMPC {

struct SlabGeometryParams {
    double center = 0.0;
    double atomisticWidth = 0.0;
    double bufferWidth = 0.0;

    /** Minimum-image |x - center| along x (np.round is round-half-even, as std::nearbyint). */
    double distance(double x, double boxX) const {
        double delta = x - center;
        delta -= boxX * std::nearbyint(delta / boxX);
        return std::fabs(delta);
    }

    /** w(x) in [0, 1]. */
    double weight(double x, double boxX) const {
        double s = distance(x, boxX);
        double half = 0.5 * atomisticWidth;
        if (bufferWidth == 0.0)
            return s < half ? 1.0 : 0.0;
        if (s < half)
            return 1.0;
        double depth = (s - half) / bufferWidth;
        if (depth < 0.0) depth = 0.0;
        if (depth >= 1.0)
            return 0.0; // cos^2(pi/2) is 3.7e-33 in floating point; the MPC side is exactly w = 0 (as switching.py)
        double c = std::cos((0.5 * M_PI) * depth);
        return c * c;
    }

    /** True strictly inside a hybrid layer (0 < depth < bufferWidth), as SlabGeometry.in_buffer. */
    bool inBuffer(double x, double boxX) const {
        double depth = distance(x, boxX) - 0.5 * atomisticWidth;
        return depth > 0.0 && depth < bufferWidth;
    }
};

} // namespace OpenMMMPC

#endif
