#ifndef OPENMM_MPC_WEIGHTED_LJ_KERNEL_IMPL_H_
#define OPENMM_MPC_WEIGHTED_LJ_KERNEL_IMPL_H_

// The state of WeightedLJKernel. Its neighbour list (cell list and Verlet half list) is built in
// LJNeighbourList.cpp, the forces are computed in WeightedLJKernel.cpp (pair loop: LJPairLoop.cpp).
// See WeightedLJKernel.cpp for the data layout.

#include "LJVector.h"
#include "Parallel.h"
#include "WeightedLJKernel.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {
namespace lj {

struct alignas(64) ThreadAcc {
    double out[8];
    double maxDisp2;
    int changed;
    int invalidWeight;
    int invalidPos;
};

} // namespace lj

struct WeightedLJKernel::Impl {
    typedef lj::ThreadAcc ThreadAcc;
    template <class T>
    using AlignedBuffer = lj::AlignedBuffer<T>;

    // parameters
    double sigma, epsilon, cutoff, skin;
    double rc2, sig2, c48, c24, c4, uc, tiny;
    double rcap = 0.0, rcap2 = 0.0, fcap = 0.0;
    int numThreads = 0;
    std::shared_ptr<Workers> pool;  // none with one thread

    // state of the last build
    bool valid = false;
    int N = -1;        // number of particles at the last build
    int Na = 0;        // active particles
    double box[3] = {0, 0, 0};
    int ncell[3] = {1, 1, 1};
    int cellMode = 0;
    long long rebuilds = 0;
    long long listPairs = 0;

    std::vector<int> slot;    // N: sorted index or -1
    std::vector<int> orig;    // Na: original index
    std::vector<int> cellOf;  // Na: cell of sorted particle
    std::vector<int> cellStart;
    std::vector<int> cellCount;
    AlignedBuffer<double> pos4;  // (Na+1)*4
    AlignedBuffer<double> ref4;  // Na*4 (w unused)
    std::vector<int> nbStart;    // Na+1
    std::vector<int> nbList;     // padded
    std::vector<int> nbCount;    // Na, padded counts
    std::vector<std::vector<int>> tlList;  // per-thread build lists
    std::vector<size_t> tlUsed;            // used entries of tlList[t]
    std::vector<AlignedBuffer<double>> fbuf;
    std::vector<int> part;        // numThreads+1, compute partition (sorted i)
    std::vector<int> buildPart;   // numThreads+1
    std::vector<ThreadAcc> acc;
    std::vector<int> tmpActive;   // scratch for rebuild
    std::vector<double> tmpPos;   // scratch for rebuild (3 per active)
    std::vector<double> wx, wy, wz;  // Na: wrapped positions at the last build (sorted order)
    std::vector<std::vector<int>> tlExtra;  // per-thread scratch of phase A
    std::vector<int> extraOrig;             // active particles not in the list (original index)
    std::vector<double> extraPos;           // their x, y, z, w
    int numExtra = 0, numLeavers = 0;
    int maxExtras() const { return Na / 32 + 16; }

    Impl(double sigma, double epsilon, double cutoff, double skin, int numThreads);
    void setThreads(int numThreads);
    /** Runs f(t) on each of the numThreads threads (Parallel.h: on OpenMM's ThreadPool), returns when all are done. */
    template <class F>
    void runThreads(F& f);

    // neighbour list (LJNeighbourList.cpp)
    void chooseCells();
    void rebuild(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights);
    void buildRange(int t);
    void buildRangeSub(int t);
    void buildRangeShift(int t);
    void buildRangeSmall(int t);
    size_t padList(std::vector<int>& out, size_t before, size_t used, int i, long long& pairs);
        inline int cellIndex(double x, double y, double z) const {
            int c[3];
            const double p[3] = {x, y, z};
            for (int d = 0; d < 3; ++d) {
                int k = (int)(p[d] * (ncell[d] / box[d]));
                if (k >= ncell[d]) k = ncell[d] - 1;
                if (k < 0) k = 0;
                c[d] = k;
            }
            return (c[2] * ncell[1] + c[1]) * ncell[0] + c[0];
        }
        // List radius with a relative margin of 1e-10 so that rounding can never drop a needed pair.
        double listRadius2() const {
            const double rl = (cutoff + skin) * (1.0 + 1e-10);
            return rl * rl;
        }

    // forces (WeightedLJKernel.cpp)
    void pairScalar(const double* a, const double* b, double* fa, double* fbj, double* out, bool vir) const;
    void computeExtras(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights, double* fb,
                       double* out, bool vir);
    double compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                   const OpenMM::Vec3& boxLengths, std::vector<OpenMM::Vec3>& forces, double* virial);
};

template <class F>
void WeightedLJKernel::Impl::runThreads(F& f) {
    parallel(pool.get(), [&f](int t, int) { f(t); });
}

} // namespace OpenMMMPC

#endif
