/**
 * Cell lists on the device, shared by the collision (mpcCollision.cc) and the weighted LJ
 * (weightedLJ.cc): each particle's cell and an int atomic count per cell come from the caller's
 * binning kernel; then the counts' prefix sum, a slot per particle (atomics: in any order), and a
 * per-cell sort by System index that undoes that order, so sums over a cell's members run in the
 * CPU's order and nothing depends on the launch configuration. Defines: SCAN_SIZE.
 */

/** cellOfAtom of a particle in no cell (a non-colliding solute particle; an LJ particle with w = 0). */
#define NO_CELL 0xFFFFFFFFu

/** One work group of SCAN_SIZE: cellStart = exclusive prefix sum of cellCount, which is reset to 0 for mpcScatter. */
KERNEL void mpcCellStarts(int numCells, GLOBAL int* RESTRICT cellCount, GLOBAL int* RESTRICT cellStart) {
    LOCAL int partial[SCAN_SIZE];
    const int t = LOCAL_ID;
    const int begin = (int) (((mm_long) numCells * t) / SCAN_SIZE), end = (int) (((mm_long) numCells * (t + 1)) / SCAN_SIZE);
    int sum = 0;
    for (int c = begin; c < end; c++)
        sum += cellCount[c];
    partial[t] = sum;
    SYNC_THREADS;
    if (t == 0) {
        int run = 0;
        for (int j = 0; j < SCAN_SIZE; j++) {
            const int value = partial[j];
            partial[j] = run;
            run += value;
        }
    }
    SYNC_THREADS;
    int run = partial[t];
    for (int c = begin; c < end; c++) {
        cellStart[c] = run;
        run += cellCount[c];
        cellCount[c] = 0;
    }
}

KERNEL void mpcScatter(int numAtoms, GLOBAL const unsigned int* RESTRICT cellOfAtom, GLOBAL const int* RESTRICT cellStart,
                       GLOBAL int* RESTRICT cellCount, GLOBAL int* RESTRICT members) {
    for (int i = GLOBAL_ID; i < numAtoms; i += GLOBAL_SIZE) {
        const unsigned int cell = cellOfAtom[i];
        if (cell != NO_CELL)
            members[cellStart[cell] + ATOMIC_ADD(&cellCount[cell], 1)] = i;
    }
}

/** Insertion sort of members[start, end) by System index (cells hold few particles). */
DEVICE void sortBySystemIndex(GLOBAL int* RESTRICT members, int start, int end, GLOBAL const int* RESTRICT atomIndex) {
    for (int a = start + 1; a < end; a++) {
        const int member = members[a], key = atomIndex[member];
        int b = a - 1;
        while (b >= start && atomIndex[members[b]] > key) {
            members[b + 1] = members[b];
            b--;
        }
        members[b + 1] = member;
    }
}
