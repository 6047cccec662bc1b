/**
 * The weighted Lennard-Jones force on the device: f_ij = w_i w_j f_ij^LJ, the pair arithmetic of
 * platforms/cpu's WeightedLJKernel (capped core, shifted energy) and SoluteLJKernel (a solute
 * particle with w = 1 and its Lorentz-Berthelot constants; no solute-solute pairs).
 *
 *   ljBin         per particle: w (from the region or per particle; 1 for a solute), its position,
 *                 and, where w > 0, its cell on a grid of edge >= r_c and a count (int atomics)
 *   mpcCellStarts, mpcScatter (cells.cc): the w > 0 particles compacted into per-cell member lists
 *   ljSortCells   per cell: members sorted by System index
 *   ljGather      per listed slot: x, y, z, w and pair type, contiguous in cell order
 *   ljForce       per cell, one work group: each member's sum over the 27 (or fewer) neighbouring
 *                 cells, in cell order and within a cell in System-index order, then one write to
 *                 OpenMM's fixed-point force buffer; the energy of each pair half from each side
 *
 * Only particles with w > 0 are listed, so the MPC fluid (w = 0) costs one ljBin work item and
 * nothing more. Each pair is computed from both sides: twice the arithmetic of a half list, but no
 * atomics and a fixed summation order, so the forces do not depend on the launch configuration and
 * a restart continues exactly. The list is rebuilt at every evaluation (no skin).
 *
 * Pair constants: pairType[system] is 0 for the solvent and k + 1 for the k-th solute particle;
 * the pair (i, j) uses row max(type_i, type_j) of pairConstants (LJ_CONSTANTS values a row).
 * Needs region.cc and cells.cc before it. Defines: COLL_REAL, SCAN_SIZE, PADDED_NUM_ATOMS, MPC_MIXED_POSITIONS.
 */

#define LJ_CONSTANTS 8 // sig2, c48, c24, c4, shift U(r_c), rcap, rcap2, fcap
#define LJ_TILE 32     // the work-group size of ljForce

KERNEL void ljBin(int numAtoms, GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection,
                  GLOBAL const int* RESTRICT atomIndex, GLOBAL const int* RESTRICT pairType,
                  GLOBAL const creal* RESTRICT particleWeights, int fromGeometry, int sphere, creal cx, creal cy, creal cz,
                  creal inner, creal bufferWidth, creal boxX, creal boxY, creal boxZ, int cellsX, int cellsY, int cellsZ,
                  GLOBAL creal* RESTRICT weightOfAtom, GLOBAL creal* RESTRICT position,
                  GLOBAL unsigned int* RESTRICT cellOfAtom, GLOBAL int* RESTRICT cellCount) {
    for (int i = GLOBAL_ID; i < numAtoms; i += GLOBAL_SIZE) {
        creal r[3];
        loadPosition(posq, posqCorrection, i, r);
        const int system = atomIndex[i];
        creal w;
        if (pairType[system] > 0)
            w = (creal) 1;
        else if (fromGeometry)
            w = regionWeight(r[0], r[1], r[2], sphere, cx, cy, cz, inner, bufferWidth, boxX, boxY, boxZ);
        else
            w = particleWeights[system];
        weightOfAtom[i] = w;
        for (int k = 0; k < 3; k++)
            position[3 * i + k] = r[k];
        if (!(w > (creal) 0)) {
            cellOfAtom[i] = NO_CELL;
            continue;
        }
        const creal box[3] = {boxX, boxY, boxZ};
        const int cells[3] = {cellsX, cellsY, cellsZ};
        int index[3];
        for (int k = 0; k < 3; k++) {
            creal x = r[k] - box[k] * floor(r[k] / box[k]);
            if (!(x >= (creal) 0 && x <= box[k])) // not finite: any cell (its forces are not finite either)
                x = (creal) 0;
            index[k] = (int) (x * (creal) cells[k] / box[k]);
            index[k] = index[k] > cells[k] - 1 ? cells[k] - 1 : index[k];
        }
        const unsigned int cell = (unsigned int) (index[0] + cellsX * (index[1] + cellsY * index[2]));
        cellOfAtom[i] = cell;
        ATOMIC_ADD(&cellCount[cell], 1);
    }
}

KERNEL void ljSortCells(int numCells, GLOBAL const int* RESTRICT cellStart, GLOBAL const int* RESTRICT cellCount,
                        GLOBAL int* RESTRICT members, GLOBAL const int* RESTRICT atomIndex) {
    for (int c = GLOBAL_ID; c < numCells; c += GLOBAL_SIZE)
        sortBySystemIndex(members, cellStart[c], cellStart[c] + cellCount[c], atomIndex);
}

/** Per listed slot: its particle's x, y, z, w and pair type, contiguous in cell order for ljForce's inner loop. */
KERNEL void ljGather(int numCells, GLOBAL const int* RESTRICT cellStart, GLOBAL const int* RESTRICT cellCount,
                     GLOBAL const int* RESTRICT members, GLOBAL const int* RESTRICT atomIndex,
                     GLOBAL const int* RESTRICT pairType, GLOBAL const creal* RESTRICT weightOfAtom,
                     GLOBAL const creal* RESTRICT position, GLOBAL creal* RESTRICT slotData, GLOBAL int* RESTRICT slotType) {
    const int listed = cellStart[numCells - 1] + cellCount[numCells - 1];
    for (int slot = GLOBAL_ID; slot < listed; slot += GLOBAL_SIZE) {
        const int i = members[slot];
        for (int k = 0; k < 3; k++)
            slotData[4 * slot + k] = position[3 * i + k];
        slotData[4 * slot + 3] = weightOfAtom[i];
        slotType[slot] = pairType[atomIndex[i]];
    }
}

/** The cells along one axis that hold neighbours of cell c: c - 1, c, c + 1 (periodic) with 3 or more, else every cell once. */
DEVICE int neighbourCells(int c, int cells, int* out) {
    if (cells < 3) {
        for (int o = 0; o < cells; o++)
            out[o] = o;
        return cells;
    }
    out[0] = c == 0 ? cells - 1 : c - 1;
    out[1] = c;
    out[2] = c == cells - 1 ? 0 : c + 1;
    return 3;
}

/**
 * One work group (LJ_TILE work items) per cell at a time: work item t holds the cell's member t (in
 * chunks of LJ_TILE where a cell holds more), and the group walks the neighbouring cells together,
 * LJ_TILE of their members at a time in local memory. Every work item of a group runs the same loop,
 * so no divergence between them; each particle still sums its pairs in one fixed order.
 */
KERNEL void ljForce(int numCells, GLOBAL const int* RESTRICT cellStart, GLOBAL const int* RESTRICT cellCount,
                    GLOBAL const int* RESTRICT members, GLOBAL const creal* RESTRICT slotData,
                    GLOBAL const int* RESTRICT slotType, GLOBAL const creal* RESTRICT pairConstants, int cellsX,
                    int cellsY, int cellsZ, creal boxX, creal boxY, creal boxZ, creal invBoxX, creal invBoxY,
                    creal invBoxZ, creal rc2, GLOBAL mm_long* RESTRICT forceBuffers, GLOBAL mixed* RESTRICT energyBuffer, int includeForces,
                    int includeEnergy) {
    LOCAL creal tileX[LJ_TILE], tileY[LJ_TILE], tileZ[LJ_TILE], tileW[LJ_TILE];
    LOCAL int tileType[LJ_TILE];
    const creal toFixed = (creal) 4294967296.0; // OpenMM's fixed-point force scale, 2^32
    mixed energy = 0;
    for (int cell = GROUP_ID; cell < numCells; cell += NUM_GROUPS) {
        const int start = cellStart[cell], count = cellCount[cell];
        const int c0 = cell % cellsX, c1 = (cell / cellsX) % cellsY, c2 = cell / (cellsX * cellsY);
        int nx[3], ny[3], nz[3];
        const int countX = neighbourCells(c0, cellsX, nx), countY = neighbourCells(c1, cellsY, ny);
        const int countZ = neighbourCells(c2, cellsZ, nz);
        for (int chunk = 0; chunk < count; chunk += LJ_TILE) {
            const int slot = start + chunk + LOCAL_ID;
            const int own = chunk + LOCAL_ID < count;
            creal xi = 0, yi = 0, zi = 0, wi = 0;
            int typeI = 0;
            if (own) {
                xi = slotData[4 * slot];
                yi = slotData[4 * slot + 1];
                zi = slotData[4 * slot + 2];
                wi = slotData[4 * slot + 3];
                typeI = slotType[slot];
            }
            creal force[3] = {0, 0, 0};
            creal pairEnergy = 0;
            for (int a = 0; a < countZ; a++)
                for (int b = 0; b < countY; b++)
                    for (int e = 0; e < countX; e++) {
                        const int neighbour = nx[e] + cellsX * (ny[b] + cellsY * nz[a]);
                        const int first = cellStart[neighbour], size = cellCount[neighbour];
                        for (int base = 0; base < size; base += LJ_TILE) {
                            SYNC_THREADS;
                            if (base + LOCAL_ID < size) {
                                const int m = first + base + LOCAL_ID;
                                tileX[LOCAL_ID] = slotData[4 * m];
                                tileY[LOCAL_ID] = slotData[4 * m + 1];
                                tileZ[LOCAL_ID] = slotData[4 * m + 2];
                                tileW[LOCAL_ID] = slotData[4 * m + 3];
                                tileType[LOCAL_ID] = slotType[m];
                            }
                            SYNC_THREADS;
                            const int loaded = size - base < LJ_TILE ? size - base : LJ_TILE;
                            if (!own)
                                continue;
                            for (int k = 0; k < loaded; k++) {
                                if (first + base + k == slot)
                                    continue;
                                const creal dx = xi - tileX[k] - boxX * rint((xi - tileX[k]) * invBoxX);
                                const creal dy = yi - tileY[k] - boxY * rint((yi - tileY[k]) * invBoxY);
                                const creal dz = zi - tileZ[k] - boxZ * rint((zi - tileZ[k]) * invBoxZ);
                                creal r2 = dx * dx + dy * dy + dz * dz;
                                if (!(r2 < rc2))
                                    continue;
                                const int typeJ = tileType[k];
                                if (typeI > 0 && typeJ > 0) // solute-solute: the solute's own forces
                                    continue;
                                GLOBAL const creal* c = pairConstants + LJ_CONSTANTS * (typeI > typeJ ? typeI : typeJ);
                                const creal sig2 = c[0], rcap = c[5], rcap2 = c[6];
                                const int capped = r2 < rcap2;
                                const creal tiny = (creal) 1e-40 * sig2;
                                r2 = r2 > tiny ? r2 : tiny;
                                const creal inv = (creal) 1 / (capped ? rcap2 : r2);
                                const creal s2 = sig2 * inv, s6 = s2 * s2 * s2;
                                const creal ww = wi * tileW[k];
                                creal fs = ww * (s6 * (c[1] * s6 - c[2])) * inv;
                                creal u = ww * (c[3] * (s6 * (s6 - (creal) 1)) - c[4]);
                                if (capped) { // the linear continuation below the cap: |F| held at fcap
                                    const creal r = sqrt(r2);
                                    fs = fs * (rcap / r);
                                    u = u + ww * (c[7] * (rcap - r));
                                }
                                force[0] += fs * dx;
                                force[1] += fs * dy;
                                force[2] += fs * dz;
                                pairEnergy += u;
                            }
                        }
                    }
            if (own) {
                energy += (mixed) ((creal) 0.5 * pairEnergy);
                if (includeForces) {
                    const int i = members[slot];
                    for (int k = 0; k < 3; k++)
                        forceBuffers[i + k * PADDED_NUM_ATOMS] += (mm_long) (force[k] * toFixed);
                }
            }
        }
    }
    if (includeEnergy)
        energyBuffer[GLOBAL_ID] += energy;
}
