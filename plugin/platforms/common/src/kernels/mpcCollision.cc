/**
 * One MPC (SRD, random axis) collision on the device, the passes of platforms/cpu's MPCCollider:
 *
 *   mpcBinParticles   per particle: wrapped position on the shifted grid, its cell, cell counts (int atomics)
 *   mpcCellStarts     (cells.cc) one work group: exclusive prefix sum of the counts (where each cell's members start)
 *   mpcScatter        (cells.cc) per particle: its slot among its cell's members (int atomics: any order)
 *   mpcCollideCells   per cell: members sorted by System index, then the sums, the decision, the
 *                     rotation, the thermostat and the new velocities, in that one work item
 *
 * The scatter's order depends on the launch; sorting each cell's members by System index undoes
 * that, and makes every per-cell sum add its particles in the CPU's (and numpy.bincount's) order.
 * So no float atomics: the result does not depend on the launch configuration, and in double
 * precision it equals the CPU collider's up to the device's cos, sin, log and pow.
 * Needs region.cc, philox.cc and cells.cc before it. Defines: COLL_REAL (the arithmetic type), SCAN_SIZE, COLL_BLOCK,
 * MPC_MIXED_POSITIONS (posq + posqCorrection).
 */

#define MPC_DOMAIN_COLLISION 1u
#define MPC_DOMAIN_THERMOSTAT_PASS 4u
#define MPC_MAX_GAMMA_ROUNDS 64

// stats[]: the CollisionStats counts, then two error flags for the host
#define STAT_OCCUPIED 0
#define STAT_CANDIDATE 1
#define STAT_COLLIDED 2
#define STAT_COLLIDED_PARTICLES 3
#define STAT_NON_FINITE 4
#define STAT_GAMMA_FAILED 5

/** Gamma(shape, 1) by Marsaglia-Tsang in rounds, as the CPU's gammaVariate (purposes 1, 2, ...); < 0: no round accepted. */
DEVICE creal gammaVariate(unsigned int k0, unsigned int k1, unsigned int index, unsigned int step, unsigned int domain,
                          creal shape) {
    const creal d = shape - (creal) 1 / (creal) 3;
    const creal c = (creal) 1 / sqrt((creal) 9 * d);
    for (int round = 0; round < MPC_MAX_GAMMA_ROUNDS; round++) {
        MPCUniforms u = philoxUniforms(k0, k1, index, step, (unsigned int) (1 + round), domain);
        const creal normal = sqrt((creal) -2 * log(u.u[0])) * cos((creal) 6.283185307179586 * u.u[1]);
        const creal v = pow((creal) 1 + c * normal, (creal) 3);
        if (v > (creal) 0) {
            if (log(u.u[2]) < (creal) 0.5 * (normal * normal) + d - d * v + d * log(v))
                return d * v;
        }
    }
    return (creal) -1;
}

KERNEL void mpcBinParticles(int numAtoms, GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection,
                            creal shiftX, creal shiftY, creal shiftZ, creal boxX, creal boxY, creal boxZ, creal cellSize,
                            int cellsX, int cellsY, int cellsZ, GLOBAL const int* RESTRICT atomIndex,
                            GLOBAL const int* RESTRICT collides, GLOBAL unsigned int* RESTRICT cellOfAtom,
                            GLOBAL creal* RESTRICT wrapped, GLOBAL int* RESTRICT cellCount, GLOBAL int* RESTRICT stats) {
    for (int i = GLOBAL_ID; i < numAtoms; i += GLOBAL_SIZE) {
        if (!collides[atomIndex[i]]) { // a solute particle: in no cell
            cellOfAtom[i] = NO_CELL;
            continue;
        }
        creal r[3];
        loadPosition(posq, posqCorrection, i, r);
        const creal shift[3] = {shiftX, shiftY, shiftZ}, box[3] = {boxX, boxY, boxZ};
        const int cells[3] = {cellsX, cellsY, cellsZ};
        mm_long index[3];
        for (int k = 0; k < 3; k++) {
            creal s = numpyMod(r[k] + shift[k], box[k]);
            if (!(s >= (creal) 0 && s <= box[k])) { // NaN or infinite: the host raises
                stats[STAT_NON_FINITE] = 1;
                s = (creal) 0;
            }
            wrapped[3 * i + k] = s;
            index[k] = (mm_long) (s / cellSize);
            if (index[k] > cells[k] - 1)
                index[k] = cells[k] - 1;
        }
        const unsigned int cell = (unsigned int) (index[0] + (mm_long) cellsX * (index[1] + (mm_long) cellsY * index[2]));
        cellOfAtom[i] = cell;
        ATOMIC_ADD(&cellCount[cell], 1);
    }
}

/** Rodrigues rotation of (rx, ry, rz) about the unit axis, operation for operation as the CPU's rotateRelative. */
DEVICE void rotateRelative(creal rx, creal ry, creal rz, const creal* axis, creal cosA, creal sinA, creal* out) {
    const creal r[3] = {rx, ry, rz};
    const creal along = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2];
    const creal cross[3] = {axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2], axis[0] * r[1] - axis[1] * r[0]};
    const creal alongFactor = ((creal) 1 - cosA) * along;
    for (int k = 0; k < 3; k++)
        out[k] = cosA * r[k] + sinA * cross[k] + alongFactor * axis[k];
}

/**
 * Per cell: the decision of MPCCollider::decideCell, then v = v_cm + R (v - v_cm) (times the MBS
 * scale where the thermostat acts). flags: bit 0 useGeometry, 1 sphere, 2 thermostat, 3
 * thermostatOnly, 4 buffer cells, 5 atomistic cells. region: cx, cy, cz, inner, bufferWidth.
 */
KERNEL void mpcCollideCells(int numCells, GLOBAL const int* RESTRICT cellStart, GLOBAL const int* RESTRICT cellCount,
                            GLOBAL int* RESTRICT members, GLOBAL const int* RESTRICT atomIndex,
                            GLOBAL const creal* RESTRICT masses, GLOBAL const creal* RESTRICT weights,
                            GLOBAL const creal* RESTRICT wrapped, GLOBAL mixed4* RESTRICT velm, int flags,
                            unsigned int k0, unsigned int k1, unsigned int step, creal shiftX, creal shiftY, creal shiftZ,
                            creal boxX, creal boxY, creal boxZ, creal cx, creal cy, creal cz, creal inner,
                            creal bufferWidth, creal cosA, creal sinA, creal kT, GLOBAL int* RESTRICT stats) {
    const int useGeometry = flags & 1, sphere = (flags >> 1) & 1, thermostat = (flags >> 2) & 1;
    const int thermostatOnly = (flags >> 3) & 1, bufferCells = (flags >> 4) & 1, atomisticCells = (flags >> 5) & 1;
    int counts[4] = {0, 0, 0, 0};
    int gammaFailed = 0;
    for (int c = GLOBAL_ID; c < numCells; c += GLOBAL_SIZE) {
        const int count = cellCount[c];
        if (count == 0)
            continue;
        counts[STAT_OCCUPIED]++;
        if (count < 2)
            continue;
        const int start = cellStart[c], end = start + count;
        sortBySystemIndex(members, start, end, atomIndex);
        creal mass = 0, weighted = 0, weightedY = 0, weightedZ = 0, momentum[3] = {0, 0, 0};
        for (int a = start; a < end; a++) {
            const int i = members[a], system = atomIndex[i];
            const creal m = masses[system];
            mass += m;
            weighted += m * (useGeometry ? wrapped[3 * i] : weights[system]);
            if (useGeometry && sphere) {
                weightedY += m * wrapped[3 * i + 1];
                weightedZ += m * wrapped[3 * i + 2];
            }
            const mixed4 v = velm[i];
            momentum[0] += m * (creal) v.x;
            momentum[1] += m * (creal) v.y;
            momentum[2] += m * (creal) v.z;
        }
        creal cellWeight = weighted / mass;
        if (useGeometry) // w at the centre of mass, back in the unshifted frame
            cellWeight = regionWeight(weighted / mass - shiftX, weightedY / mass - shiftY, weightedZ / mass - shiftZ, sphere,
                                      cx, cy, cz, inner, bufferWidth, boxX, boxY, boxZ);
        const creal probability = (creal) 1 - cellWeight;
        int rotate = 0;
        creal axis[3] = {0, 0, 0};
        if (thermostatOnly) { // rescaled only: the buffer cells and/or the LJ-region cells
            const int bufferCell = probability > (creal) 0 && probability < (creal) 1;
            if (!((bufferCell && bufferCells) || (!(probability > (creal) 0) && atomisticCells)))
                continue;
            counts[STAT_CANDIDATE]++;
        }
        else {
            const int atomisticThermostat = thermostat && atomisticCells && !(probability > (creal) 0);
            if (!(probability > (creal) 0) && !atomisticThermostat)
                continue;
            if (probability > (creal) 0)
                counts[STAT_CANDIDATE]++;
            const MPCUniforms u = philoxUniforms(k0, k1, (unsigned int) c, step, 0u, MPC_DOMAIN_COLLISION);
            rotate = u.u[2] < probability;
            if (!rotate && !atomisticThermostat && !(thermostat && bufferCells && probability < (creal) 1))
                continue;
            if (rotate) {
                counts[STAT_COLLIDED]++;
                counts[STAT_COLLIDED_PARTICLES] += count;
                const creal cosTheta = (creal) 2 * u.u[0] - (creal) 1;
                const creal sinTheta = sqrt(fmax((creal) 0, (creal) 1 - cosTheta * cosTheta));
                const creal phi = (creal) 6.283185307179586 * u.u[1];
                axis[0] = sinTheta * cos(phi);
                axis[1] = sinTheta * sin(phi);
                axis[2] = cosTheta;
            }
        }
        const creal vcm[3] = {momentum[0] / mass, momentum[1] / mass, momentum[2] / mass};
        creal scale = (creal) 1;
        if (thermostat) { // twice the kinetic energy of the (rotated) relative velocities, in the CPU's order
            creal kinetic = 0;
            for (int a = start; a < end; a++) {
                const int i = members[a];
                const mixed4 v = velm[i];
                creal out[3] = {(creal) v.x - vcm[0], (creal) v.y - vcm[1], (creal) v.z - vcm[2]};
                if (rotate)
                    rotateRelative(out[0], out[1], out[2], axis, cosA, sinA, out);
                kinetic += masses[atomIndex[i]] * (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
            }
            const unsigned int domain = thermostatOnly ? MPC_DOMAIN_THERMOSTAT_PASS : MPC_DOMAIN_COLLISION;
            const creal gamma = gammaVariate(k0, k1, (unsigned int) c, step, domain, (creal) 1.5 * (creal) (count - 1));
            if (gamma < (creal) 0)
                gammaFailed = 1;
            const creal target = kT * gamma, cellKinetic = (creal) 0.5 * kinetic;
            scale = cellKinetic > (creal) 0 ? sqrt(target / cellKinetic) : (creal) 1;
        }
        for (int a = start; a < end; a++) {
            const int i = members[a];
            mixed4 v = velm[i];
            creal out[3] = {(creal) v.x - vcm[0], (creal) v.y - vcm[1], (creal) v.z - vcm[2]};
            if (rotate)
                rotateRelative(out[0], out[1], out[2], axis, cosA, sinA, out);
            if (thermostat) {
                v.x = (mixed) (vcm[0] + out[0] * scale);
                v.y = (mixed) (vcm[1] + out[1] * scale);
                v.z = (mixed) (vcm[2] + out[2] * scale);
            }
            else {
                v.x = (mixed) (vcm[0] + out[0]);
                v.y = (mixed) (vcm[1] + out[1]);
                v.z = (mixed) (vcm[2] + out[2]);
            }
            velm[i] = v;
        }
    }
    // The counts of the work group, one atomic each (integers: the order does not matter).
    LOCAL int groupCounts[4 * COLL_BLOCK];
    for (int k = 0; k < 4; k++)
        groupCounts[4 * LOCAL_ID + k] = counts[k];
    if (gammaFailed)
        stats[STAT_GAMMA_FAILED] = 1;
    SYNC_THREADS;
    if (LOCAL_ID == 0) {
        for (int k = 0; k < 4; k++) {
            int total = 0;
            for (int t = 0; t < LOCAL_SIZE; t++)
                total += groupCounts[4 * t + k];
            if (total != 0)
                ATOMIC_ADD(&stats[k], total);
        }
    }
}
