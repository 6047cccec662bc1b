/**
 * The buffer force on the device: BufferForceImpl::computeForce, particle by particle. Slab: F_x(x)
 * on particles strictly inside a hybrid layer, U = -integral_0^x F; sphere: F(r) r-hat in the shell,
 * U from r clamped to the shell. The table's linear interpolant on nodes h apart; cumulative[k] is
 * its integral from node 0 to node k in units of h (host-computed, as the CPU does). Each particle is
 * one work item's, so its forces go into OpenMM's fixed-point force buffer without atomics (the
 * queue runs the force kernels one after another). With tau != 0 the motion correction U = tau v.G
 * and its force are added in the layer, G interpolated from field as F from table (BufferForceImpl::evaluate). Needs region.cc before it. Defines: COLL_REAL,
 * PADDED_NUM_ATOMS, MPC_MIXED_POSITIONS.
 */

DEVICE creal bufferInterpolate(creal q, creal h, int intervals, GLOBAL const creal* RESTRICT table,
                               GLOBAL const creal* RESTRICT cumulative, creal* force) {
    const creal scaled = q / h;
    int node = (int) floor(scaled);
    node = node < 0 ? 0 : (node > intervals - 1 ? intervals - 1 : node);
    const creal t = scaled - (creal) node;
    const creal f0 = table[node], f1 = table[node + 1];
    *force = f0 + t * (f1 - f0);
    return -h * (cumulative[node] + t * f0 + (creal) 0.5 * t * t * (f1 - f0));
}

/** The motion correction's G at q, linearly interpolated on the table's nodes, and its slope dG/dq. */
DEVICE void fieldInterpolate(creal q, creal h, int intervals, GLOBAL const creal* RESTRICT field, creal* value,
                             creal* slope) {
    const creal scaled = q / h;
    int node = (int) floor(scaled);
    node = node < 0 ? 0 : (node > intervals - 1 ? intervals - 1 : node);
    const creal t = scaled - (creal) node;
    const creal g0 = field[node], g1 = field[node + 1];
    *value = g0 + t * (g1 - g0);
    *slope = (g1 - g0) / h;
}

/** Whether r lies strictly inside the hybrid layer (the sphere's shell, or a slab's buffer). */
DEVICE bool inBufferLayer(const creal* r, int sphere, creal cx, creal cy, creal cz, creal inner, creal bufferWidth,
                          creal boxX, creal boxY, creal boxZ) {
    if (sphere) {
        const creal d[3] = {minimumImage(r[0] - cx, boxX), minimumImage(r[1] - cy, boxY), minimumImage(r[2] - cz, boxZ)};
        const creal distance = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        return distance > inner && distance < inner + bufferWidth;
    }
    const creal depth = fabs(minimumImage(r[0] - cx, boxX)) - inner;
    return depth > (creal) 0 && depth < bufferWidth;
}

KERNEL void mpcBufferForce(int numAtoms, GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection,
                           GLOBAL mm_long* RESTRICT forceBuffers, GLOBAL mixed* RESTRICT energyBuffer,
                           GLOBAL const creal* RESTRICT table, GLOBAL const creal* RESTRICT cumulative, int intervals,
                           creal h, int sphere, creal cx, creal cy, creal cz, creal inner, creal bufferWidth,
                           creal boxX, creal boxY, creal boxZ, int includeForces, int includeEnergy,
                           int sumLayer, GLOBAL mm_ulong* RESTRICT layerSum, creal tau, creal vx, creal vy, creal vz,
                           GLOBAL const creal* RESTRICT field) {
    const creal toFixed = (creal) 4294967296.0; // OpenMM's fixed-point force scale, 2^32
    mixed energy = 0;
    for (int i = GLOBAL_ID; i < numAtoms; i += GLOBAL_SIZE) {
        creal r[3];
        loadPosition(posq, posqCorrection, i, r);
        creal f[3] = {0, 0, 0};
        creal radial;
        bool inLayer = true; // the test of inBufferLayer, from the distances this branch needs anyway
        if (sphere) {
            const creal d[3] = {minimumImage(r[0] - cx, boxX), minimumImage(r[1] - cy, boxY), minimumImage(r[2] - cz, boxZ)};
            const creal distance = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            const creal outer = inner + bufferWidth;
            const creal clamped = fmin(fmax(distance, inner), outer);
            energy += (mixed) bufferInterpolate(clamped, h, intervals, table, cumulative, &radial);
            inLayer = distance > inner && distance < outer;
            if (inLayer) {
                for (int k = 0; k < 3; k++)
                    f[k] = radial * d[k] / distance;
                if (tau != (creal) 0) { // U = tau G(r) (v.r-hat), as BufferForceImpl::evaluate
                    const creal v[3] = {vx, vy, vz};
                    creal g, gSlope;
                    fieldInterpolate(distance, h, intervals, field, &g, &gSlope);
                    const creal u = (vx * d[0] + vy * d[1] + vz * d[2]) / distance;
                    energy += (mixed) (tau * g * u);
                    for (int k = 0; k < 3; k++)
                        f[k] -= tau * (gSlope * u * d[k] / distance + g / distance * (v[k] - u * d[k] / distance));
                }
            }
        }
        else {
            const creal depth = fabs(minimumImage(r[0] - cx, boxX)) - inner;
            if (!(depth > (creal) 0 && depth < bufferWidth))
                continue;
            const creal x = r[0] - boxX * floor(r[0] / boxX);
            energy += (mixed) bufferInterpolate(x, h, intervals, table, cumulative, &radial);
            f[0] = radial;
            if (tau != (creal) 0) { // U = tau v_x G_x(x)
                creal g, gSlope;
                fieldInterpolate(x, h, intervals, field, &g, &gSlope);
                energy += (mixed) (tau * vx * g);
                f[0] -= tau * vx * gSlope;
            }
        }
        if (includeForces)
            for (int k = 0; k < 3; k++)
                if (f[k] != (creal) 0)
                    forceBuffers[i + k * PADDED_NUM_ATOMS] += (mm_long) (f[k] * toFixed);
        if (sumLayer && inLayer) {
            for (int k = 0; k < 3; k++)
                ATOMIC_ADD(&layerSum[k], (mm_ulong) ((mm_long) (f[k] * toFixed)));
            ATOMIC_ADD(&layerSum[3], (mm_ulong) 1);
        }
    }
    if (includeEnergy)
        energyBuffer[GLOBAL_ID] += energy;
}

/** The layer's mean force (from mpcBufferForce's fixed-point sums) subtracted from each of its particles. */
KERNEL void mpcBufferRemoveMean(int numAtoms, GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection,
                                GLOBAL mm_long* RESTRICT forceBuffers, GLOBAL const mm_long* RESTRICT layerSum, int sphere,
                                creal cx, creal cy, creal cz, creal inner, creal bufferWidth, creal boxX, creal boxY,
                                creal boxZ) {
    const mm_long count = layerSum[3];
    if (count == 0)
        return;
    const mm_long mean[3] = {layerSum[0] / count, layerSum[1] / count, layerSum[2] / count};
    for (int i = GLOBAL_ID; i < numAtoms; i += GLOBAL_SIZE) {
        creal r[3];
        loadPosition(posq, posqCorrection, i, r);
        if (inBufferLayer(r, sphere, cx, cy, cz, inner, bufferWidth, boxX, boxY, boxZ))
            for (int k = 0; k < 3; k++)
                forceBuffers[i + k * PADDED_NUM_ATOMS] -= mean[k];
    }
}
