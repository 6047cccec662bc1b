#ifndef OPENMM_MPC_WEIGHTED_LJ_KERNEL_H_
#define OPENMM_MPC_WEIGHTED_LJ_KERNEL_H_

/*
 * Weighted Lennard-Jones pair force for the AdResS-style LJ/MPC coupling.
 *
 *   f_ij = w_i w_j f_ij^LJ,   U = sum_{i<j, r<rc} w_i w_j (U_LJ(r) - U_LJ(rc)),
 *   U_LJ = 4 eps [(sigma/r)^12 - (sigma/r)^6], orthorhombic periodic box, minimum image,
 *   no gradient-of-w terms.
 *
 * Particles with w <= 0 are "inactive": they are not in the neighbour structure and cost nothing
 * in the pair loop; their force entries are never touched.
 *
 * Implementation: cell list + Verlet half list (i<j) with skin over the active particles only,
 * particles re-sorted by cell at every list build, double precision throughout, 4-wide SIMD pair
 * loop (AVX2 at run time when the CPU has it, SSE2 otherwise; both give bit-identical results),
 * OpenMM's ThreadPool with per-thread force buffers reduced in a fixed order. Sources: the neighbour
 * list in src/LJNeighbourList.cpp, the pair loop in src/LJPairLoop.cpp, the rest in src/WeightedLJKernel.cpp.
 *
 * The neighbour list is rebuilt when
 *   - it was never built, or N or the number of threads changed,
 *   - the set of active particles (w > 0) changed by more than a few particles (more than
 *     Na/32 + 16 joined, or more than Na/4 + 16 left, Na = active count at the last build),
 *   - the box edge lengths changed (exact comparison),
 *   - any active particle moved by more than skin/2 (minimum-image displacement, so re-wrapping
 *     of positions by the caller does not trigger a rebuild) since the last build,
 *   - forceRebuild() was called.
 * Weights may change freely between calls without a rebuild. Small changes of the active set, as
 * happen at every step when particles cross the edge of a w > 0 slab, do not rebuild either:
 * a particle whose w dropped to 0 keeps its list entries with weight 0 (they contribute exactly
 * zero, its force entry is not touched) until the next build; a particle that became active is
 * handled by a cell search at every call until the next build (exact, same formula).
 *
 * Thread safety: one instance must not be used by two threads at the same time (compute() uses
 * internal scratch state); separate instances are independent. With numThreads > 1 the instance
 * uses the process's team of numThreads threads (Parallel.h: the caller and OpenMM::ThreadPool workers,
 * shared with the other kernels; instances used from two threads take turns per phase); with one
 * thread it runs inline.
 *
 * Accuracy: double precision throughout, same arithmetic as a brute-force minimum-image loop on the
 * caller's coordinates; results depend on the thread count only through the summation order
 * (~1e-16 relative). Positions are used as given: |x| must stay far below 2^51 box lengths. Two
 * active particles at (almost) the same point give huge but finite forces (r^2 is clamped at
 * 1e-40 sigma^2).
 *
 * Cost (argon, rho* = 0.8, rc = 2.5 sigma, 2 cores; measured with the earlier private thread pool, not
 * re-measured on OpenMM's ThreadPool): ~1e-8 s per list pair and core; a list build
 * costs ~2-3 force calls. Passing virial == nullptr saves ~5%. skin ~0.1 nm (0.3 sigma) is a good
 * default for dt of 2-10 fs.
 */

#include "openmm/Vec3.h"
#include <functional>

#include <memory>
#include <vector>

namespace OpenMMMPC {

class WeightedLJKernel {
public:
    /**
     * sigma, epsilon: LJ parameters (nm, kJ/mol); cutoff r_c (nm) > 0; skin (nm) >= 0 (Verlet
     * list radius is cutoff + skin); numThreads >= 1 (<= 0 means std::thread::hardware_concurrency()).
     * Throws std::invalid_argument on bad parameters.
     */
    WeightedLJKernel(double sigma, double epsilon, double cutoff, double skin, int numThreads);
    ~WeightedLJKernel();
    WeightedLJKernel(const WeightedLJKernel&) = delete;
    WeightedLJKernel& operator=(const WeightedLJKernel&) = delete;
    WeightedLJKernel(WeightedLJKernel&&) noexcept;
    WeightedLJKernel& operator=(WeightedLJKernel&&) noexcept;

    /**
     * positions (nm, may be unwrapped), weights (N, in [0,1]), box edge lengths (nm).
     * ADDS w_i w_j f_ij (kJ/mol/nm) into forces (size N, caller-zeroed or accumulated);
     * returns sum w_i w_j (U(r) - U(rc)) in kJ/mol; if virial != nullptr, writes the 3x3 pair
     * virial W_ab = sum_{i<j} r_ij,a F_ij,b (kJ/mol, row-major 9 doubles; r_ij = r_i - r_j
     * minimum image, F_ij force on i from j).
     * Throws std::invalid_argument if sizes differ, a weight is outside [0,1] or NaN, an active
     * particle has a non-finite position, a box edge is not positive, or cutoff > half the
     * smallest box edge. On a throw, forces and virial are not modified.
     */
    double compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                   const OpenMM::Vec3& boxLengths, std::vector<OpenMM::Vec3>& forces, double* virial);

    /**
     * Capped core: below capDistance (nm, in [0, cutoff); 0 = no cap, the default) the pair force
     * is held at its magnitude there and the energy continues linearly, U(rcap) + F(rcap)(rcap - r).
     * Throws std::invalid_argument outside that range.
     */
    void setCapDistance(double capDistance);
    double getCapDistance() const;

    /** Runs body(begin, end) over [0, count) in one contiguous range per thread of the instance's team
        (inline with one thread), and returns when all are done: for the caller's per-particle work
        beside the pairs, without a second team competing for the cores. */
    void forEachRange(int count, const std::function<void(int, int)>& body);

    /** Changes the number of worker threads (incl. the calling thread); forces a list rebuild. */
    void setNumThreads(int numThreads);
    int getNumThreads() const;

    // ---- diagnostics (cheap, for tests and benchmarks) ----
    /** Number of neighbour-list builds so far. */
    long long getNumRebuilds() const;
    /** Number of active particles (w > 0) at the last call. */
    int getNumActive() const;
    /** Active particles at the last call that joined the active set after the last list build
        (handled by a per-call cell search until the next build). */
    int getNumUnlisted() const;
    /** Number of (i<j) pairs in the current Verlet list (without SIMD padding). */
    long long getNumListPairs() const;
    /** Cell-list variant of the last build: 2 = cells >= (rc+skin)/2 with a pruned 5x5x5 stencil,
        1 = cells >= rc+skin with 27 neighbour cells, 0 = small box (< 3 cells on some edge). */
    int getCellMode() const;
    /** Invalidates the neighbour list; the next compute() rebuilds it. */
    void forceRebuild();
    /** True if the 4-wide pair loop runs with AVX2 on this CPU (else SSE2). */
    static bool usesAVX2();

private:
    struct Impl;
    std::unique_ptr<Impl> impl;
};

} // namespace OpenMMMPC

#endif
