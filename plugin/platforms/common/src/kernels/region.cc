/**
 * What the device programs share: creal, the arithmetic type (COLL_REAL: double where the device has
 * it), and the region's geometry of internal/RegionWeight.h, operation for operation. First in every
 * program, so its pragma covers them all: no contraction into fused multiply-adds where the
 * platform lets a program say so (OpenCL), as the host code is compiled with -ffp-contract=off.
 */

#ifdef __OPENCL_VERSION__
#pragma OPENCL FP_CONTRACT OFF
#endif

typedef COLL_REAL creal;

/** np.mod for b > 0, branch for branch as the CPU's numpyMod. */
DEVICE creal numpyMod(creal a, creal b) {
    if (b > (creal) 0) {
        if (a >= (creal) 0 && a < b)
            return a == (creal) 0 ? (creal) 0 : a;
        if (a < (creal) 0 && a > -b)
            return a + b;
        if (a >= b && a < (creal) 2 * b)
            return a - b;
    }
    creal mod = fmod(a, b);
    if (mod != (creal) 0) {
        if ((b < (creal) 0) != (mod < (creal) 0))
            mod += b;
    }
    else
        mod = copysign((creal) 0, b);
    return mod;
}

/** Particle i's position in creal: posq, plus posqCorrection in mixed precision (MPC_MIXED_POSITIONS). */
DEVICE void loadPosition(GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection, int i, creal* r) {
    const real4 p = posq[i];
    r[0] = (creal) p.x;
    r[1] = (creal) p.y;
    r[2] = (creal) p.z;
#ifdef MPC_MIXED_POSITIONS
    const real4 q = posqCorrection[i];
    r[0] += (creal) q.x;
    r[1] += (creal) q.y;
    r[2] += (creal) q.z;
#endif
}

DEVICE creal minimumImage(creal delta, creal box) {
    return delta - box * rint(delta / box); // rint: round half to even, as std::nearbyint and np.round
}

/** RegionGeometry::weight (internal/RegionWeight.h): w of a slab (x only) or a sphere at (x, y, z). */
DEVICE creal regionWeight(creal x, creal y, creal z, int sphere, creal cx, creal cy, creal cz, creal inner,
                          creal bufferWidth, creal boxX, creal boxY, creal boxZ) {
    creal s;
    if (!sphere)
        s = fabs(minimumImage(x - cx, boxX));
    else {
        const creal dx = minimumImage(x - cx, boxX), dy = minimumImage(y - cy, boxY), dz = minimumImage(z - cz, boxZ);
        s = sqrt(dx * dx + dy * dy + dz * dz);
    }
    if (bufferWidth == (creal) 0)
        return s < inner ? (creal) 1 : (creal) 0;
    if (s < inner)
        return (creal) 1;
    creal depth = (s - inner) / bufferWidth;
    if (depth < (creal) 0)
        depth = (creal) 0;
    if (depth >= (creal) 1)
        return (creal) 0;
    const creal c = cos((creal) 1.5707963267948966 * depth);
    return c * c;
}

