#ifndef OPENMM_MPC_REGION_WEIGHT_H_
#define OPENMM_MPC_REGION_WEIGHT_H_

// The switching weight of openmm_mpc/physics/geometry.py (SlabGeometry, SphereGeometry, with
// CosSquaredSwitching), written operation for operation like the NumPy code so that both round alike.

#include <cmath>
#include <vector>

namespace OpenMMMPC {

/** The buffer force's motion correction U = time * velocity . G (BufferForce::setMotionCorrection). */
struct MotionCorrection {
    double time = 0.0;                   ///< ps; 0: none
    double velocity[3] = {0.0, 0.0, 0.0}; ///< the region's, nm/ps
    std::vector<double> field;           ///< G on the table's nodes (the table itself unless one was given)
    bool active() const { return time != 0.0 && (velocity[0] != 0.0 || velocity[1] != 0.0 || velocity[2] != 0.0); }
};

struct RegionGeometry {
    bool sphere = false;
    double center[3] = {0.0, 0.0, 0.0}; ///< a slab uses center[0] (its mid-plane's x)
    double inner = 0.0;                 ///< where the buffer starts: half the slab's width, or the sphere's radius
    double bufferWidth = 0.0;

    static RegionGeometry slab(double center, double atomisticWidth, double bufferWidth) {
        RegionGeometry g;
        g.center[0] = center;
        g.inner = 0.5 * atomisticWidth;
        g.bufferWidth = bufferWidth;
        return g;
    }

    static RegionGeometry ball(const double center[3], double radius, double bufferWidth) {
        RegionGeometry g;
        g.sphere = true;
        for (int k = 0; k < 3; k++)
            g.center[k] = center[k];
        g.inner = radius;
        g.bufferWidth = bufferWidth;
        return g;
    }

    /**
     * x rounded to the nearest integer, ties to even: std::nearbyint in the default rounding mode (and
     * np.round), but inline, for the per-particle loops. Adding and subtracting 1.5 * 2^52 leaves no
     * fraction bits for |x| < 2^51, so the adder rounds; larger |x| are whole numbers or go to nearbyint.
     */
    static double roundHalfEven(double x) {
        const double shift = 6755399441055744.0; // 1.5 * 2^52
        return std::fabs(x) < 2251799813685248.0 ? (x + shift) - shift : std::nearbyint(x);
    }

    /** Minimum image of ``delta`` (np.round is round-half-even, as roundHalfEven). */
    static double minimumImage(double delta, double box) {
        return delta - box * roundHalfEven(delta / box);
    }

    /** Slab: minimum-image |x - center| along x. */
    double distance(double x, double boxX) const {
        return std::fabs(minimumImage(x - center[0], boxX));
    }

    /** |x - center| (slab) or the minimum-image distance r to the centre (sphere), (dx^2 + dy^2) + dz^2 as NumPy. */
    double distance(const double r[3], const double box[3]) const {
        if (!sphere)
            return distance(r[0], box[0]);
        double d[3];
        for (int k = 0; k < 3; k++)
            d[k] = minimumImage(r[k] - center[k], box[k]);
        return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }

    /** w at distance s from the centre, in [0, 1]. */
    double weightAt(double s) const {
        if (bufferWidth == 0.0)
            return s < inner ? 1.0 : 0.0;
        if (s < inner)
            return 1.0;
        double depth = (s - inner) / bufferWidth;
        if (depth < 0.0) depth = 0.0;
        if (depth >= 1.0)
            return 0.0; // cos^2(pi/2) is 3.7e-33 in floating point; the MPC side is exactly w = 0 (as switching.py)
        double c = std::cos((0.5 * M_PI) * depth);
        return c * c;
    }

    double weight(const double r[3], const double box[3]) const { return weightAt(distance(r, box)); }

    /** True strictly inside the hybrid layer (0 < depth < bufferWidth), as the geometries' in_buffer. */
    bool inBuffer(const double r[3], const double box[3]) const {
        double depth = distance(r, box) - inner;
        return depth > 0.0 && depth < bufferWidth;
    }
};

} // namespace OpenMMMPC

#endif
