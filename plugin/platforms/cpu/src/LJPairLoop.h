#ifndef OPENMM_MPC_LJ_PAIR_LOOP_H_
#define OPENMM_MPC_LJ_PAIR_LOOP_H_

// The 4-wide pair loop of WeightedLJKernel over a Verlet half list.

namespace OpenMMMPC {
namespace lj {

struct PairArgs {
    const double* pos4;  // sorted, 4 doubles per particle, Na+1 entries
    const int* nbStart;
    const int* nbList;
    double Lx, Ly, Lz, iLx, iLy, iLz;
    double rc2, sig2, c48, c24, c4, uc, tiny;
    double rcap, rcap2, fcap;  // capped core: below rcap the pair force is held at fcap (rcap2 = 0: no cap)
};

/**
 * Pair forces of the sorted particles [i0, i1) with their list neighbours: subtracted from / added to
 * fb (4 doubles per sorted slot); out[0] = energy, out[1..6] = virial xx, xy, xz, yy, yz, zz (only if vir).
 * AVX2 when the CPU has it (unless OPENMM_MPC_LJ_NO_AVX2 is set), else SSE2; both bit-identical.
 */
void pairLoop(const PairArgs& args, int i0, int i1, double* fb, double* out, bool vir);

/** True if pairLoop runs with AVX2 on this CPU. */
bool haveAVX2();

} // namespace lj
} // namespace OpenMMMPC

#endif
