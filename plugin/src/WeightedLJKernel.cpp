/*
 * Weighted Lennard-Jones kernel: see WeightedLJKernel.h for the contract.
 *
 * Data layout (all in "sorted" order, i.e. the particles active at the last build, sorted by cell):
 *   pos4[4k..4k+3]  = x, y, z (as given by the caller, not wrapped) and weight w of sorted particle
 *                     k < Na; slot Na is a dummy particle (position 0, weight 0) that pads each
 *                     neighbour list to a multiple of 4, so that every SIMD group is full.
 *   ref4            = positions at the last build (displacement test, minimum image).
 *   wx, wy, wz      = wrapped positions at the last build (cell assignment and list build only).
 *   nbStart/nbList  = CSR half list: for sorted i, the j > i with |r_ij| < (cutoff + skin)(1 + 1e-10).
 *   fbuf[t]         = per-thread force buffer (4 doubles per slot: sorted particles, dummy, and in
 *                     thread 0's buffer also the "extras", see below).
 * Pair separations are r_i - r_j - L rint((r_i - r_j)/L) from the caller's coordinates, i.e. the
 * same arithmetic as a brute-force minimum-image loop.
 * Thread t computes the pair forces of i in [part[t], part[t+1]) (ranges balanced by pair count), so
 * it only writes buffer entries >= part[t]; the reduction sums the buffers in thread order.
 * Active-set changes between builds: a particle whose w became 0 ("leaver") keeps its slot with
 * weight 0 and its last position; a particle whose w became > 0 ("extra") is handled by a cell
 * search at every call (computeExtras) until the next build.
 */

#include "WeightedLJKernel.h"

// The 32-byte vector helpers below are static and always inlined, so no vector crosses a call ABI;
// silence GCC's note about the AVX calling convention in the baseline build.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define WLJ_X86 1
#endif

namespace OpenMMMPC {

namespace {

// ------------------------------------------------------------------------------------------------
// 64-byte aligned growable buffer (never shrinks; no allocation once large enough).
template <class T>
class AlignedBuffer {
public:
    AlignedBuffer() = default;
    AlignedBuffer(const AlignedBuffer&) = delete;
    AlignedBuffer& operator=(const AlignedBuffer&) = delete;
    AlignedBuffer(AlignedBuffer&& o) noexcept : p(o.p), cap(o.cap) { o.p = nullptr; o.cap = 0; }
    ~AlignedBuffer() { std::free(p); }
    void reserve(size_t n) {
        if (n <= cap) return;
        size_t bytes = ((std::max<size_t>(n, 1) * sizeof(T) + 63) / 64) * 64;
        void* q = std::aligned_alloc(64, bytes);
        if (q == nullptr) throw std::bad_alloc();
        std::free(p);
        p = static_cast<T*>(q);
        cap = bytes / sizeof(T);
    }
    T* data() { return p; }
    const T* data() const { return p; }
    T& operator[](size_t i) { return p[i]; }
    const T& operator[](size_t i) const { return p[i]; }

private:
    T* p = nullptr;
    size_t cap = 0;
};

// ------------------------------------------------------------------------------------------------
// Minimal persistent thread pool: run(f) calls f(0) on the caller and f(1..n-1) on the workers,
// and returns when all are done. Workers spin briefly, then block on a condition variable.
class Pool {
public:
    explicit Pool(int n) : nthreads(n) {
        for (int t = 1; t < n; ++t) workers.emplace_back([this, t] { workerLoop(t); });
    }
    ~Pool() {
        {
            std::lock_guard<std::mutex> lk(mtx);
            quit = true;
            generation.fetch_add(1, std::memory_order_release);
        }
        cvStart.notify_all();
        for (auto& w : workers) w.join();
    }
    int size() const { return nthreads; }

    template <class F>
    void run(F& f) {
        if (nthreads == 1) {
            f(0);
            return;
        }
        fn = [](void* c, int t) { (*static_cast<F*>(c))(t); };
        ctx = &f;
        remaining.store(nthreads - 1, std::memory_order_relaxed);
        {
            std::lock_guard<std::mutex> lk(mtx);
            generation.fetch_add(1, std::memory_order_release);
        }
        cvStart.notify_all();
        try {
            f(0);
        } catch (...) {
            std::lock_guard<std::mutex> lk(mtx);
            if (!error) error = std::current_exception();
        }
        bool done = false;
        {
            const auto t0 = std::chrono::steady_clock::now();
            for (int spin = 0; !done; ++spin) {
                done = remaining.load(std::memory_order_acquire) == 0;
                if (done) break;
                pause();
                if ((spin & 63) == 63 && std::chrono::steady_clock::now() - t0 > kSpinTime) break;
            }
        }
        std::unique_lock<std::mutex> lk(mtx);
        if (!done) cvDone.wait(lk, [this] { return remaining.load(std::memory_order_acquire) == 0; });
        if (error) {
            std::exception_ptr e = error;
            error = nullptr;
            std::rethrow_exception(e);
        }
    }

private:
    // spin this long before blocking (phases of one compute() follow each other within microseconds;
    // between calls the workers sleep and leave the cores to the rest of OpenMM)
    static constexpr std::chrono::microseconds kSpinTime{50};
    static void pause() {
#ifdef WLJ_X86
        _mm_pause();
#endif
    }
    void workerLoop(int t) {
        unsigned seen = 0;
        while (true) {
            unsigned g = generation.load(std::memory_order_acquire);
            const auto t0 = std::chrono::steady_clock::now();
            for (int spin = 0; g == seen; ++spin) {
                pause();
                g = generation.load(std::memory_order_acquire);
                if ((spin & 63) == 63 && std::chrono::steady_clock::now() - t0 > kSpinTime) break;
            }
            if (g == seen) {
                std::unique_lock<std::mutex> lk(mtx);
                cvStart.wait(lk, [&] { return generation.load(std::memory_order_acquire) != seen; });
                g = generation.load(std::memory_order_acquire);
            }
            seen = g;
            if (quit) return;
            try {
                fn(ctx, t);
            } catch (...) {
                std::lock_guard<std::mutex> lk(mtx);
                if (!error) error = std::current_exception();
            }
            if (remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) {
                std::lock_guard<std::mutex> lk(mtx);
                cvDone.notify_one();
            }
        }
    }

    int nthreads;
    std::vector<std::thread> workers;
    std::mutex mtx;
    std::condition_variable cvStart, cvDone;
    std::atomic<unsigned> generation{0};
    std::atomic<int> remaining{0};
    bool quit = false;  // written under mtx before the generation bump
    std::exception_ptr error;  // first exception thrown by a task, rethrown by run()
    void (*fn)(void*, int) = nullptr;
    void* ctx = nullptr;
};

// ------------------------------------------------------------------------------------------------
// The pair loop, written once with GCC vector extensions and compiled twice (AVX2 / baseline).
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

struct PairArgs {
    const double* pos4;  // sorted, 4 doubles per particle, Na+1 entries
    const int* nbStart;
    const int* nbList;
    double Lx, Ly, Lz, iLx, iLy, iLz;
    double rc2, sig2, c48, c24, c4, uc, tiny;
    double rcap, rcap2, fcap;  // capped core: below rcap the pair force is held at fcap (rcap2 = 0: no cap)
};

static inline __attribute__((always_inline)) v4d splat(double a) { return v4d{a, a, a, a}; }

static inline __attribute__((always_inline)) v4d load4(const double* p) {
    v4d r;
    std::memcpy(&r, p, sizeof(r));
    return r;
}

static inline __attribute__((always_inline)) void store4(double* p, const v4d& v) { std::memcpy(p, &v, sizeof(v)); }

// 4x4 transpose of rows r0..r3 into columns c0..c3.
static inline __attribute__((always_inline)) void transpose4(const v4d& r0, const v4d& r1, const v4d& r2, const v4d& r3, v4d& c0, v4d& c1,
                                                             v4d& c2, v4d& c3) {
    const v4l m0{0, 4, 2, 6}, m1{1, 5, 3, 7}, lo{0, 1, 4, 5}, hi{2, 3, 6, 7};
    v4d t0 = __builtin_shuffle(r0, r1, m0);  // a0 b0 a2 b2
    v4d t1 = __builtin_shuffle(r0, r1, m1);  // a1 b1 a3 b3
    v4d t2 = __builtin_shuffle(r2, r3, m0);  // c0 d0 c2 d2
    v4d t3 = __builtin_shuffle(r2, r3, m1);  // c1 d1 c3 d3
    c0 = __builtin_shuffle(t0, t2, lo);      // a0 b0 c0 d0
    c1 = __builtin_shuffle(t1, t3, lo);      // a1 b1 c1 d1
    c2 = __builtin_shuffle(t0, t2, hi);      // a2 b2 c2 d2
    c3 = __builtin_shuffle(t1, t3, hi);      // a3 b3 c3 d3
}

// d - L * rint(d / L) with round-half-even via the 1.5*2^52 trick (exact for |d/L| < 2^51; identical
// in the AVX2 and SSE2 builds, and equal to std::nearbyint in the default rounding mode).
static inline __attribute__((always_inline)) v4d minImage(const v4d& d, const v4d& L, const v4d& invL, const v4d& magic) {
    v4d k = (d * invL + magic) - magic;
    return d - L * k;
}

static inline __attribute__((always_inline)) double hsum(const v4d& v) { return (v[0] + v[1]) + (v[2] + v[3]); }

// Gather of 4 particle rows (x, y, z, w) into columns, and scatter-subtract of 4 force rows.
// Generic version (any target; lowered to SSE2 in the baseline build).
struct GSGeneric {
    static inline __attribute__((always_inline)) void gather(const double* pos, int j0, int j1, int j2, int j3, v4d& X,
                                                             v4d& Y, v4d& Z, v4d& W) {
        transpose4(load4(pos + 4 * (size_t)j0), load4(pos + 4 * (size_t)j1), load4(pos + 4 * (size_t)j2),
                   load4(pos + 4 * (size_t)j3), X, Y, Z, W);
    }
    static inline __attribute__((always_inline)) void scatterSub(double* fb, int j0, int j1, int j2, int j3, const v4d& fx,
                                                                 const v4d& fy, const v4d& fz) {
        v4d q0, q1, q2, q3;
        transpose4(fx, fy, fz, splat(0.0), q0, q1, q2, q3);
        double* p0 = fb + 4 * (size_t)j0;
        double* p1 = fb + 4 * (size_t)j1;
        double* p2 = fb + 4 * (size_t)j2;
        double* p3 = fb + 4 * (size_t)j3;
        store4(p0, load4(p0) - q0);
        store4(p1, load4(p1) - q1);
        store4(p2, load4(p2) - q2);
        store4(p3, load4(p3) - q3);
    }
};

#ifdef WLJ_X86
// AVX version: 128-bit halves + in-lane unpacks, no cross-lane permutes (slow on some AMD cores).
// Pure data movement, so results are bitwise those of GSGeneric.
struct GSAVX {
    static inline __attribute__((target("avx2"))) void gather(const double* pos, int j0, int j1, int j2,
                                                                           int j3, v4d& X, v4d& Y, v4d& Z, v4d& W) {
        const double* p0 = pos + 4 * (size_t)j0;
        const double* p1 = pos + 4 * (size_t)j1;
        const double* p2 = pos + 4 * (size_t)j2;
        const double* p3 = pos + 4 * (size_t)j3;
        const __m256d A = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p0)), _mm_loadu_pd(p2), 1);
        const __m256d B = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p1)), _mm_loadu_pd(p3), 1);
        const __m256d C = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p0 + 2)), _mm_loadu_pd(p2 + 2), 1);
        const __m256d D = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p1 + 2)), _mm_loadu_pd(p3 + 2), 1);
        X = (v4d)_mm256_unpacklo_pd(A, B);
        Y = (v4d)_mm256_unpackhi_pd(A, B);
        Z = (v4d)_mm256_unpacklo_pd(C, D);
        W = (v4d)_mm256_unpackhi_pd(C, D);
    }
    static inline __attribute__((target("avx2"))) void scatterSub(double* fb, int j0, int j1, int j2,
                                                                               int j3, const v4d& fx, const v4d& fy, const v4d& fz) {
        const __m256d P = _mm256_unpacklo_pd((__m256d)fx, (__m256d)fy);  // fx0 fy0 | fx2 fy2
        const __m256d Q = _mm256_unpackhi_pd((__m256d)fx, (__m256d)fy);  // fx1 fy1 | fx3 fy3
        const __m256d R = _mm256_unpacklo_pd((__m256d)fz, _mm256_setzero_pd());  // fz0 0 | fz2 0
        const __m256d S = _mm256_unpackhi_pd((__m256d)fz, _mm256_setzero_pd());  // fz1 0 | fz3 0
        double* p0 = fb + 4 * (size_t)j0;
        double* p1 = fb + 4 * (size_t)j1;
        double* p2 = fb + 4 * (size_t)j2;
        double* p3 = fb + 4 * (size_t)j3;
        _mm_storeu_pd(p0, _mm_sub_pd(_mm_loadu_pd(p0), _mm256_castpd256_pd128(P)));
        _mm_storeu_pd(p0 + 2, _mm_sub_pd(_mm_loadu_pd(p0 + 2), _mm256_castpd256_pd128(R)));
        _mm_storeu_pd(p1, _mm_sub_pd(_mm_loadu_pd(p1), _mm256_castpd256_pd128(Q)));
        _mm_storeu_pd(p1 + 2, _mm_sub_pd(_mm_loadu_pd(p1 + 2), _mm256_castpd256_pd128(S)));
        _mm_storeu_pd(p2, _mm_sub_pd(_mm_loadu_pd(p2), _mm256_extractf128_pd(P, 1)));
        _mm_storeu_pd(p2 + 2, _mm_sub_pd(_mm_loadu_pd(p2 + 2), _mm256_extractf128_pd(R, 1)));
        _mm_storeu_pd(p3, _mm_sub_pd(_mm_loadu_pd(p3), _mm256_extractf128_pd(Q, 1)));
        _mm_storeu_pd(p3 + 2, _mm_sub_pd(_mm_loadu_pd(p3 + 2), _mm256_extractf128_pd(S, 1)));
    }
};
#endif

// out[0] = energy, out[1..6] = virial xx, xy, xz, yy, yz, zz (only if VIR).
template <bool VIR, class GS>
static inline __attribute__((always_inline)) void pairBody(const PairArgs& a, int i0, int i1, double* fb,
                                                           double* out) {
    const double* pos = a.pos4;
    const v4d Lx = splat(a.Lx), Ly = splat(a.Ly), Lz = splat(a.Lz);
    const v4d iLx = splat(a.iLx), iLy = splat(a.iLy), iLz = splat(a.iLz), magic = splat(6755399441055744.0);
    const v4d rc2 = splat(a.rc2), sig2 = splat(a.sig2), c48 = splat(a.c48), c24 = splat(a.c24);
    const v4d c4 = splat(a.c4), uc = splat(a.uc), tiny = splat(a.tiny), one = splat(1.0);
    const v4d rcap = splat(a.rcap), rcap2 = splat(a.rcap2), fcap = splat(a.fcap);
    v4d eacc = splat(0.0);
    v4d vxx = eacc, vxy = eacc, vxz = eacc, vyy = eacc, vyz = eacc, vzz = eacc;
    for (int i = i0; i < i1; ++i) {
        const double* pi = pos + 4 * (size_t)i;
        const v4d xi = splat(pi[0]), yi = splat(pi[1]), zi = splat(pi[2]), wi = splat(pi[3]);
        v4d fxi = splat(0.0), fyi = fxi, fzi = fxi;
        const int* nb = a.nbList + a.nbStart[i];
        const int* ne = a.nbList + a.nbStart[i + 1];
        for (; nb < ne; nb += 4) {
            const int j0 = nb[0], j1 = nb[1], j2 = nb[2], j3 = nb[3];
            v4d X, Y, Z, W;
            GS::gather(pos, j0, j1, j2, j3, X, Y, Z, W);
            const v4d dx = minImage(xi - X, Lx, iLx, magic);
            const v4d dy = minImage(yi - Y, Ly, iLy, magic);
            const v4d dz = minImage(zi - Z, Lz, iLz, magic);
            v4d r2 = dx * dx + dy * dy + dz * dz;
            const v4l inside = r2 < rc2;
            const v4l capped = r2 < rcap2;
            r2 = r2 > tiny ? r2 : tiny;  // keeps the dummy/padding lanes finite
            // Below the cap distance the LJ terms are evaluated at rcap, then corrected (rarely taken).
            const v4d r2e = capped ? rcap2 : r2;
            const v4d inv = one / r2e;
            const v4d s2 = sig2 * inv;
            const v4d s6 = s2 * s2 * s2;
            const v4d ww = wi * W;
            v4d fsRaw = ww * (s6 * (c48 * s6 - c24)) * inv;
            v4d eRaw = ww * (c4 * (s6 * (s6 - one)) - uc);
            if (capped[0] | capped[1] | capped[2] | capped[3]) {
                const v4d r = v4d{std::sqrt(r2[0]), std::sqrt(r2[1]), std::sqrt(r2[2]), std::sqrt(r2[3])};
                fsRaw = capped ? fsRaw * (rcap / r) : fsRaw;           // |F| = fcap, F/r = fcap / r
                eRaw = capped ? eRaw + ww * (fcap * (rcap - r)) : eRaw;  // U(rcap) + fcap (rcap - r)
            }
            const v4d fs = (v4d)((v4l)fsRaw & inside);
            eacc += (v4d)((v4l)eRaw & inside);
            const v4d fx = fs * dx, fy = fs * dy, fz = fs * dz;
            fxi += fx;
            fyi += fy;
            fzi += fz;
            if (VIR) {
                vxx += fx * dx;
                vxy += fx * dy;
                vxz += fx * dz;
                vyy += fy * dy;
                vyz += fy * dz;
                vzz += fz * dz;
            }
            GS::scatterSub(fb, j0, j1, j2, j3, fx, fy, fz);
        }
        double* pf = fb + 4 * (size_t)i;
        pf[0] += hsum(fxi);
        pf[1] += hsum(fyi);
        pf[2] += hsum(fzi);
    }
    out[0] = hsum(eacc);
    if (VIR) {
        // F_ij = fs r_ij, so W_ab = sum fs dx_a dx_b.
        out[1] = hsum(vxx);
        out[2] = hsum(vxy);
        out[3] = hsum(vxz);
        out[4] = hsum(vyy);
        out[5] = hsum(vyz);
        out[6] = hsum(vzz);
    }
}

static void pairDefault(const PairArgs& a, int i0, int i1, double* fb, double* out, bool vir) {
    if (vir)
        pairBody<true, GSGeneric>(a, i0, i1, fb, out);
    else
        pairBody<false, GSGeneric>(a, i0, i1, fb, out);
}

#ifdef WLJ_X86
// flatten: inlines pairBody and the GSAVX helpers into this AVX2 function.
__attribute__((target("avx2"), flatten)) static void pairAVX2(const PairArgs& a, int i0, int i1, double* fb, double* out,
                                                     bool vir) {
    if (vir)
        pairBody<true, GSAVX>(a, i0, i1, fb, out);
    else
        pairBody<false, GSAVX>(a, i0, i1, fb, out);
}
static bool detectAVX2() {
    const char* off = std::getenv("OPENMM_MPC_LJ_NO_AVX2");  // for testing the baseline path
    if (off != nullptr && off[0] != '\0' && off[0] != '0') return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2");
}
#endif

static bool haveAVX2() {
#ifdef WLJ_X86
    static const bool v = detectAVX2();
    return v;
#else
    return false;
#endif
}

static inline double wrap(double x, double L, double invL) {
    double y = x - L * std::floor(x * invL);
    if (y >= L) y -= L;  // rounding at the upper edge
    if (y < 0.0) y += L;
    if (y >= L || y < 0.0) y = 0.0;  // only for |x| so large that y lost all precision
    return y;
}

// Periodic wrap of a neighbour-cell index in [-n, 2n) into [0, n); shift is the image offset of that
// cell's particles, so r_ij = (x_i - shift) - x_j.
static inline int wrapCell(int index, int n, double length, double& shift) {
    shift = 0.0;
    if (index < 0) {
        shift = -length;
        return index + n;
    }
    if (index >= n) {
        shift = length;
        return index - n;
    }
    return index;
}

// round-to-nearest image for arbitrary differences (displacement test)
// Same arithmetic as the vector minImage (IEEE semantics: no -ffast-math, so it is not folded).
static inline double minImageAny(double d, double L, double invL) {
    const double k = (d * invL + 6755399441055744.0) - 6755399441055744.0;
    return d - L * k;
}

// Appends to o the j in [jb, je) with |(a - r_j)|^2 < rl2 (branch-free, 4 candidates at a time);
// returns how many. o must have room for je - jb entries.
__attribute__((noinline)) static size_t testRange(const double* __restrict X, const double* __restrict Y,
                                                  const double* __restrict Z, int jb, int je, double ax, double ay,
                                                  double az, double rl2, int* __restrict o) {
    size_t cnt = 0;
    int j = jb;
    const v4d axv = splat(ax), ayv = splat(ay), azv = splat(az), rlv = splat(rl2);
    for (; j + 4 <= je; j += 4) {
        const v4d dx = axv - load4(X + j), dy = ayv - load4(Y + j), dz = azv - load4(Z + j);
        const v4l m = (dx * dx + dy * dy + dz * dz) < rlv;  // -1 where inside
        o[cnt] = j;
        cnt -= (size_t)m[0];
        o[cnt] = j + 1;
        cnt -= (size_t)m[1];
        o[cnt] = j + 2;
        cnt -= (size_t)m[2];
        o[cnt] = j + 3;
        cnt -= (size_t)m[3];
    }
    for (; j < je; ++j) {
        const double dx = ax - X[j], dy = ay - Y[j], dz = az - Z[j];
        o[cnt] = j;
        cnt += (dx * dx + dy * dy + dz * dz < rl2) ? 1 : 0;
    }
    return cnt;
}

struct alignas(64) ThreadAcc {
    double out[8];
    double maxDisp2;
    int changed;
    int invalidWeight;
    int invalidPos;
};

} // namespace

// ================================================================================================
struct WeightedLJKernel::Impl {
    // parameters
    double sigma, epsilon, cutoff, skin;
    double rc2, sig2, c48, c24, c4, uc, tiny;
    double rcap = 0.0, rcap2 = 0.0, fcap = 0.0;
    int numThreads;
    std::unique_ptr<Pool> pool;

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

    Impl(double sigma_, double epsilon_, double cutoff_, double skin_, int nt)
        : sigma(sigma_), epsilon(epsilon_), cutoff(cutoff_), skin(skin_) {
        if (!(sigma > 0.0) || !std::isfinite(sigma)) throw std::invalid_argument("WeightedLJKernel: sigma must be > 0");
        if (!(epsilon >= 0.0) || !std::isfinite(epsilon))
            throw std::invalid_argument("WeightedLJKernel: epsilon must be >= 0");
        if (!(cutoff > 0.0) || !std::isfinite(cutoff))
            throw std::invalid_argument("WeightedLJKernel: cutoff must be > 0");
        if (!(skin >= 0.0) || !std::isfinite(skin)) throw std::invalid_argument("WeightedLJKernel: skin must be >= 0");
        rc2 = cutoff * cutoff;
        sig2 = sigma * sigma;
        c48 = 48.0 * epsilon;
        c24 = 24.0 * epsilon;
        c4 = 4.0 * epsilon;
        double s6c = std::pow(sig2 / rc2, 3);
        uc = c4 * (s6c * (s6c - 1.0));
        tiny = 1e-40 * sig2;
        setThreads(nt);
    }

    void setThreads(int nt) {
        if (nt <= 0) nt = std::max(1u, std::thread::hardware_concurrency());
        if (pool && pool->size() == nt) return;
        pool.reset();
        pool.reset(new Pool(nt));
        numThreads = nt;
        acc.assign(nt, ThreadAcc());
        tlList.resize(nt);
        tlUsed.assign(nt, 0);
        tlExtra.resize(nt);
        fbuf.clear();
        fbuf.resize(nt);
        part.assign(nt + 1, 0);
        buildPart.assign(nt + 1, 0);
        valid = false;
    }

    // --------------------------------------------------------------------------------------------
    // cellMode 2: cells of edge >= rl/2, at least 5 per edge, 5x5x5 stencil pruned per particle;
    // cellMode 1: cells of edge >= rl, at least 3 per edge, 27 cells with per-cell-pair shifts;
    // cellMode 0: small box (some edge has < 3 cells of edge rl): distinct cells, minimum image.
    void chooseCells() {
        const double rl = cutoff + skin;
        long long m[3];
        for (int d = 0; d < 3; ++d) m[d] = std::max(1LL, (long long)std::floor(box[d] / (0.5 * rl)));
        const long long cap2 = std::max(125LL, 2LL * Na);  // not (many) more cells than particles
        while (m[0] * m[1] * m[2] > cap2) {
            int d = (m[0] >= m[1] && m[0] >= m[2]) ? 0 : (m[1] >= m[2] ? 1 : 2);
            m[d] = std::max(1LL, (m[d] * 3) / 4);
        }
        if (m[0] >= 5 && m[1] >= 5 && m[2] >= 5) {
            cellMode = 2;
            for (int d = 0; d < 3; ++d) ncell[d] = (int)m[d];
            return;
        }
        long long n[3];
        for (int d = 0; d < 3; ++d) n[d] = std::max(1LL, (long long)std::floor(box[d] / rl));
        const long long cap = std::max(27LL, 2LL * Na);
        while (n[0] * n[1] * n[2] > cap) {
            int d = (n[0] >= n[1] && n[0] >= n[2]) ? 0 : (n[1] >= n[2] ? 1 : 2);
            n[d] = std::max(1LL, n[d] / 2);
        }
        for (int d = 0; d < 3; ++d) ncell[d] = (int)n[d];
        cellMode = (n[0] >= 3 && n[1] >= 3 && n[2] >= 3) ? 1 : 0;
    }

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

    // Builds the sorted arrays, cell list and Verlet list from scratch.
    void rebuild(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights) {
        const int n = (int)positions.size();
        const double invL[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
        // 1. active set, wrapped positions
        tmpActive.clear();
        tmpPos.clear();
        for (int i = 0; i < n; ++i) {
            if (weights[i] > 0.0) {
                tmpActive.push_back(i);
                tmpPos.push_back(wrap(positions[i][0], box[0], invL[0]));
                tmpPos.push_back(wrap(positions[i][1], box[1], invL[1]));
                tmpPos.push_back(wrap(positions[i][2], box[2], invL[2]));
            }
        }
        Na = (int)tmpActive.size();
        N = n;
        chooseCells();
        const int nc = ncell[0] * ncell[1] * ncell[2];
        // 2. counting sort by cell
        cellCount.assign(nc, 0);
        cellStart.assign(nc + 1, 0);
        std::vector<int>& cellTmp = nbCount;  // reuse as scratch: cell of active particle a
        cellTmp.resize(std::max(Na, 1));
        for (int a = 0; a < Na; ++a) {
            int c = cellIndex(tmpPos[3 * a], tmpPos[3 * a + 1], tmpPos[3 * a + 2]);
            cellTmp[a] = c;
            cellCount[c]++;
        }
        for (int c = 0; c < nc; ++c) cellStart[c + 1] = cellStart[c] + cellCount[c];
        slot.assign(n, -1);
        orig.resize(Na);
        cellOf.resize(Na);
        wx.resize(Na);
        wy.resize(Na);
        wz.resize(Na);
        pos4.reserve(4 * (size_t)(Na + 1));
        ref4.reserve(4 * (size_t)(Na + 1));
        std::fill(cellCount.begin(), cellCount.end(), 0);
        for (int a = 0; a < Na; ++a) {
            const int c = cellTmp[a];
            const int k = cellStart[c] + cellCount[c]++;
            const int i = tmpActive[a];
            orig[k] = i;
            slot[i] = k;
            cellOf[k] = c;
            double* p = &pos4[4 * (size_t)k];
            p[0] = positions[i][0];
            p[1] = positions[i][1];
            p[2] = positions[i][2];
            p[3] = weights[i];
            wx[k] = tmpPos[3 * a];
            wy[k] = tmpPos[3 * a + 1];
            wz[k] = tmpPos[3 * a + 2];
            double* r = &ref4[4 * (size_t)k];
            r[0] = p[0];
            r[1] = p[1];
            r[2] = p[2];
            r[3] = 0.0;
        }
        {
            double* p = &pos4[4 * (size_t)Na];  // dummy
            p[0] = p[1] = p[2] = p[3] = 0.0;
        }
        // 3. neighbour lists, in parallel over contiguous ranges of sorted i
        nbCount.assign(Na, 0);
        for (int t = 0; t <= numThreads; ++t) buildPart[t] = (int)((long long)Na * t / numThreads);
        auto build = [this](int t) { buildRange(t); };
        pool->run(build);
        // 4. CSR
        nbStart.resize(Na + 1);
        nbStart[0] = 0;
        for (int k = 0; k < Na; ++k) nbStart[k + 1] = nbStart[k] + nbCount[k];
        nbList.resize(std::max<size_t>(nbStart[Na], 1));
        auto concat = [this](int t) {
            const int off = nbStart[buildPart[t]];
            if (tlUsed[t] > 0) std::memcpy(nbList.data() + off, tlList[t].data(), tlUsed[t] * sizeof(int));
        };
        pool->run(concat);
        // 5. compute partition balanced by list length (+ a per-particle overhead)
        const long long total = (long long)nbStart[Na] + 8LL * Na;
        part[0] = 0;
        for (int t = 1; t < numThreads; ++t) {
            const long long target = total * t / numThreads;
            // smallest k with nbStart[k] + 8k >= target
            int lo = part[t - 1], hi = Na;
            while (lo < hi) {
                int mid = (lo + hi) / 2;
                if ((long long)nbStart[mid] + 8LL * mid >= target)
                    hi = mid;
                else
                    lo = mid + 1;
            }
            part[t] = lo;
        }
        part[numThreads] = Na;
        for (int t = 0; t < numThreads; ++t) fbuf[t].reserve(4 * (size_t)(Na + 1));
        valid = true;
        rebuilds++;
    }

    void buildRange(int t) {
        if (cellMode == 2)
            buildRangeSub(t);
        else if (cellMode == 1)
            buildRangeShift(t);
        else
            buildRangeSmall(t);
    }

    // List radius with a relative margin of 1e-10 so that rounding can never drop a needed pair.
    double listRadius2() const {
        const double rl = (cutoff + skin) * (1.0 + 1e-10);
        return rl * rl;
    }

    void buildRangeSub(int t) {
        std::vector<int>& out = tlList[t];
        long long pairs = 0;
        const int k0 = buildPart[t], k1 = buildPart[t + 1];
        const double rl2 = listRadius2();
        const int nx = ncell[0], ny = ncell[1], nz = ncell[2];
        const double hx = box[0] / nx, hy = box[1] / ny, hz = box[2] / nz;
        const double* X = wx.data();
        const double* Y = wy.data();
        const double* Z = wz.data();
        size_t used = 0;
        if (out.size() < 64) out.resize(64);
        // squared lower bound of the distance along one edge to the cells at offsets -2..2
        auto edge = [](double x, int c, double h, double* e) {
            double lo = x - c * h;
            lo = lo < 0.0 ? 0.0 : (lo > h ? h : lo);
            const double hi = h - lo;
            e[0] = (lo + h) * (lo + h);
            e[1] = lo * lo;
            e[2] = 0.0;
            e[3] = hi * hi;
            e[4] = (hi + h) * (hi + h);
        };
        for (int i = k0; i < k1; ++i) {
            const size_t before = used;
            const int c = cellOf[i];
            const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
            const double xi = X[i], yi = Y[i], zi = Z[i];
            double ex[5], ey[5], ez[5];
            edge(xi, cx, hx, ex);
            edge(yi, cy, hy, ey);
            edge(zi, cz, hz, ez);
            for (int oz = -2; oz <= 2; ++oz) {
                const double rz = ez[oz + 2];
                if (rz >= rl2) continue;
                double sz;
                const int zz = wrapCell(cz + oz, nz, box[2], sz);
                for (int oy = -2; oy <= 2; ++oy) {
                    const double ryz = rz + ey[oy + 2];
                    if (ryz >= rl2) continue;
                    double sy;
                    const int yy = wrapCell(cy + oy, ny, box[1], sy);
                    // rows are stored in (z, y) order: a row before i's row holds only j < i
                    const int rowIdx = zz * ny + yy;
                    const int myRow = cz * ny + cy;
                    if (rowIdx < myRow) continue;
                    int oxa = -2, oxb = 2;
                    while (oxa <= 0 && ryz + ex[oxa + 2] >= rl2) ++oxa;
                    while (oxb >= 0 && ryz + ex[oxb + 2] >= rl2) --oxb;
                    const int row = rowIdx * nx;
                    const double ay = yi - sy, az = zi - sz;
                    const int a0 = cx + oxa, b0 = cx + oxb;  // cell x range, unwrapped
                    // up to three contiguous segments: wrapped below 0, inside, wrapped above nx
                    int segA[3], segB[3];
                    double segS[3];
                    int nseg = 0;
                    if (a0 < 0) {
                        segA[nseg] = a0 + nx;
                        segB[nseg] = std::min(b0, -1) + nx;
                        segS[nseg++] = -box[0];
                    }
                    {
                        const int a = std::max(a0, 0), b = std::min(b0, nx - 1);
                        if (a <= b) {
                            segA[nseg] = a;
                            segB[nseg] = b;
                            segS[nseg++] = 0.0;
                        }
                    }
                    if (b0 >= nx) {
                        segA[nseg] = std::max(a0, nx) - nx;
                        segB[nseg] = b0 - nx;
                        segS[nseg++] = box[0];
                    }
                    for (int sg = 0; sg < nseg; ++sg) {
                        int jb = cellStart[row + segA[sg]];
                        const int je = cellStart[row + segB[sg] + 1];
                        if (rowIdx == myRow) {
                            if (je <= i + 1) continue;
                            if (jb <= i) jb = i + 1;
                        }
                        if (jb >= je) continue;
                        if (out.size() < used + (size_t)(je - jb) + 4) out.resize(2 * (used + (je - jb)) + 64);
                        used += testRange(X, Y, Z, jb, je, xi - segS[sg], ay, az, rl2, out.data() + used);
                    }
                }
            }
            const size_t cnt = used - before;
            pairs += (long long)cnt;
            const size_t padded = (cnt + 3) & ~(size_t)3;
            if (out.size() < before + padded) out.resize(2 * (before + padded) + 64);
            for (size_t q = cnt; q < padded; ++q) out[before + q] = Na;
            used = before + padded;
            nbCount[i] = (int)padded;
        }
        tlUsed[t] = used;
        acc[t].out[7] = (double)pairs;
    }

    // Grid of at least 3 cells per edge: each of the 27 neighbour cells is a distinct cell with one
    // periodic shift, so candidates are tested with wrapped coordinates and no minimum image.
    void buildRangeShift(int t) {
        std::vector<int>& out = tlList[t];
        long long pairs = 0;
        const int k0 = buildPart[t], k1 = buildPart[t + 1];
        const double rl2 = listRadius2();
        const int nx = ncell[0], ny = ncell[1], nz = ncell[2];
        const double* X = wx.data();
        const double* Y = wy.data();
        const double* Z = wz.data();
        // worst case per particle: all particles of 27 cells
        size_t used = 0;
        if (out.size() < 64) out.resize(64);
        for (int i = k0; i < k1; ++i) {
            const size_t before = used;
            const int c = cellOf[i];
            const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
            const double xi = X[i], yi = Y[i], zi = Z[i];
            for (int oz = -1; oz <= 1; ++oz) {
                double sz;
                const int zz = wrapCell(cz + oz, nz, box[2], sz);
                for (int oy = -1; oy <= 1; ++oy) {
                    double sy;
                    const int yy = wrapCell(cy + oy, ny, box[1], sy);
                    // the three cells of one x-row: shifts differ only in x
                    for (int ox = -1; ox <= 1; ++ox) {
                        double sx;
                        const int xx = wrapCell(cx + ox, nx, box[0], sx);
                        const int cc = (zz * ny + yy) * nx + xx;
                        int jb = cellStart[cc];
                        const int je = cellStart[cc + 1];
                        if (je <= i + 1) continue;
                        if (jb <= i) jb = i + 1;
                        if (out.size() < used + (size_t)(je - jb) + 4) out.resize(2 * (used + (je - jb)) + 64);
                        // image of cell cc next to i is at x_j + s, so r_ij = (x_i - s) - x_j
                        used += testRange(X, Y, Z, jb, je, xi - sx, yi - sy, zi - sz, rl2, out.data() + used);
                    }
                }
            }
            const size_t cnt = used - before;
            pairs += (long long)cnt;
            const size_t padded = (cnt + 3) & ~(size_t)3;
            if (out.size() < before + padded) out.resize(2 * (before + padded) + 64);
            for (size_t q = cnt; q < padded; ++q) out[before + q] = Na;
            used = before + padded;
            nbCount[i] = (int)padded;
        }
        tlUsed[t] = used;
        acc[t].out[7] = (double)pairs;
    }

    // Fewer than 3 cells on some edge: distinct neighbour cells only, minimum image per candidate.
    void buildRangeSmall(int t) {
        std::vector<int>& out = tlList[t];
        out.clear();
        long long pairs = 0;
        const int k0 = buildPart[t], k1 = buildPart[t + 1];
        const double rl2 = listRadius2();
        const int nx = ncell[0], ny = ncell[1], nz = ncell[2];
        int offs[3][3], noff[3];
        for (int d = 0; d < 3; ++d) {
            if (ncell[d] >= 3) {
                noff[d] = 3;
                offs[d][0] = -1;
                offs[d][1] = 0;
                offs[d][2] = 1;
            } else if (ncell[d] == 2) {
                noff[d] = 2;
                offs[d][0] = 0;
                offs[d][1] = 1;
            } else {
                noff[d] = 1;
                offs[d][0] = 0;
            }
        }
        const double* p4 = pos4.data();
        const double invL[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
        for (int i = k0; i < k1; ++i) {
            const size_t before = out.size();
            const int c = cellOf[i];
            const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
            const double xi = p4[4 * (size_t)i], yi = p4[4 * (size_t)i + 1], zi = p4[4 * (size_t)i + 2];
            for (int a = 0; a < noff[2]; ++a) {
                const int zz = (cz + offs[2][a] + nz) % nz;
                for (int b = 0; b < noff[1]; ++b) {
                    const int yy = (cy + offs[1][b] + ny) % ny;
                    for (int e = 0; e < noff[0]; ++e) {
                        const int xx = (cx + offs[0][e] + nx) % nx;
                        const int cc = (zz * ny + yy) * nx + xx;
                        int jb = cellStart[cc];
                        const int je = cellStart[cc + 1];
                        if (je <= i + 1) continue;
                        if (jb <= i) jb = i + 1;
                        for (int j = jb; j < je; ++j) {
                            const double dx = minImageAny(xi - p4[4 * (size_t)j], box[0], invL[0]);
                            const double dy = minImageAny(yi - p4[4 * (size_t)j + 1], box[1], invL[1]);
                            const double dz = minImageAny(zi - p4[4 * (size_t)j + 2], box[2], invL[2]);
                            if (dx * dx + dy * dy + dz * dz < rl2) out.push_back(j);
                        }
                    }
                }
            }
            const size_t cnt = out.size() - before;
            pairs += (long long)cnt;
            size_t padded = (cnt + 3) & ~(size_t)3;
            for (size_t q = cnt; q < padded; ++q) out.push_back(Na);
            nbCount[i] = (int)padded;
        }
        tlUsed[t] = out.size();
        acc[t].out[7] = (double)pairs;
    }

    // One pair, the same arithmetic as a lane of the SIMD loop. Adds the force on a to fa, on b to fb.
    inline void pairScalar(const double* a, const double* b, double* fa, double* fbj, double* out, bool vir) const {
        const double invL[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
        const double dx = minImageAny(a[0] - b[0], box[0], invL[0]);
        const double dy = minImageAny(a[1] - b[1], box[1], invL[1]);
        const double dz = minImageAny(a[2] - b[2], box[2], invL[2]);
        double r2 = dx * dx + dy * dy + dz * dz;
        if (!(r2 < rc2)) return;
        const bool capped = r2 < rcap2;
        r2 = r2 > tiny ? r2 : tiny;
        const double inv = 1.0 / (capped ? rcap2 : r2);
        const double s2 = sig2 * inv;
        const double s6 = s2 * s2 * s2;
        const double ww = a[3] * b[3];
        double fs = ww * (s6 * (c48 * s6 - c24)) * inv;
        double e = ww * (c4 * (s6 * (s6 - 1.0)) - uc);
        if (capped) {
            const double r = std::sqrt(r2);
            fs = fs * (rcap / r);
            e = e + ww * (fcap * (rcap - r));
        }
        out[0] += e;
        const double fx = fs * dx, fy = fs * dy, fz = fs * dz;
        fa[0] += fx;
        fa[1] += fy;
        fa[2] += fz;
        fbj[0] -= fx;
        fbj[1] -= fy;
        fbj[2] -= fz;
        if (vir) {
            out[1] += fx * dx;
            out[2] += fx * dy;
            out[3] += fx * dz;
            out[4] += fy * dy;
            out[5] += fy * dz;
            out[6] += fz * dz;
        }
    }

    // Pairs of the extras with the listed particles (cell search around the extra's current
    // position: listed particles are < skin/2 from where they were binned, and the stencil reaches
    // cutoff + skin) and among themselves (all pairs).
    void computeExtras(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights, double* fb,
                       double* out, bool vir) {
        const double invL[3] = {1.0 / box[0], 1.0 / box[1], 1.0 / box[2]};
        const double rl2 = listRadius2();
        const int nx = ncell[0], ny = ncell[1], nz = ncell[2];
        const int span = cellMode == 2 ? 2 : 1;
        const double* p4 = pos4.data();
        extraPos.resize(4 * (size_t)numExtra);
        for (int e = 0; e < numExtra; ++e) {
            const int i = extraOrig[e];
            extraPos[4 * e] = positions[i][0];
            extraPos[4 * e + 1] = positions[i][1];
            extraPos[4 * e + 2] = positions[i][2];
            extraPos[4 * e + 3] = weights[i];
        }
        for (int e = 0; e < numExtra; ++e) {
            const double* a = &extraPos[4 * e];
            double* fa = fb + 4 * (size_t)(Na + 1 + e);
            const double w3[3] = {wrap(a[0], box[0], invL[0]), wrap(a[1], box[1], invL[1]), wrap(a[2], box[2], invL[2])};
            const int c = Na > 0 ? cellIndex(w3[0], w3[1], w3[2]) : 0;
            const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
            const int cc[3] = {cx, cy, cz};
            // distinct cell offsets per edge (all cells if the grid is small)
            int offs[3][5], noff[3];
            double lb[3][5];  // squared lower bound of the distance along the edge
            for (int d = 0; d < 3; ++d) {
                const int nd = ncell[d];
                const double h = box[d] / nd;
                double lo = w3[d] - cc[d] * h;
                lo = lo < 0.0 ? 0.0 : (lo > h ? h : lo);
                const double hi = h - lo;
                noff[d] = 0;
                if (nd >= 2 * span + 1) {
                    for (int o = -span; o <= span; ++o) {
                        offs[d][noff[d]] = o;
                        double g = 0.0;
                        if (o > 0) g = hi + (o - 1) * h;
                        if (o < 0) g = lo + (-o - 1) * h;
                        lb[d][noff[d]++] = g * g;
                    }
                } else {
                    for (int o = 0; o < nd; ++o) {
                        offs[d][noff[d]] = o - cc[d];
                        lb[d][noff[d]++] = 0.0;
                    }
                }
            }
            if (Na > 0) {
                for (int a2 = 0; a2 < noff[2]; ++a2) {
                    if (lb[2][a2] >= rl2) continue;
                    const int zz = ((cz + offs[2][a2]) % nz + nz) % nz;
                    for (int b2 = 0; b2 < noff[1]; ++b2) {
                        if (lb[2][a2] + lb[1][b2] >= rl2) continue;
                        const int yy = ((cy + offs[1][b2]) % ny + ny) % ny;
                        for (int e2 = 0; e2 < noff[0]; ++e2) {
                            if (lb[2][a2] + lb[1][b2] + lb[0][e2] >= rl2) continue;
                            const int xx = ((cx + offs[0][e2]) % nx + nx) % nx;
                            const int cell = (zz * ny + yy) * nx + xx;
                            for (int j = cellStart[cell]; j < cellStart[cell + 1]; ++j)
                                pairScalar(a, p4 + 4 * (size_t)j, fa, fb + 4 * (size_t)j, out, vir);
                        }
                    }
                }
            }
            for (int e2 = 0; e2 < e; ++e2)
                pairScalar(a, &extraPos[4 * e2], fa, fb + 4 * (size_t)(Na + 1 + e2), out, vir);
        }
    }

    // --------------------------------------------------------------------------------------------
    double compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                   const OpenMM::Vec3& boxLengths, std::vector<OpenMM::Vec3>& forces, double* virial) {
        const int n = (int)positions.size();
        if ((int)weights.size() != n)
            throw std::invalid_argument("WeightedLJKernel::compute: weights.size() != positions.size()");
        if ((int)forces.size() != n)
            throw std::invalid_argument("WeightedLJKernel::compute: forces.size() != positions.size()");
        for (int d = 0; d < 3; ++d)
            if (!(boxLengths[d] > 0.0) || !std::isfinite(boxLengths[d]))
                throw std::invalid_argument("WeightedLJKernel::compute: box edge lengths must be > 0");
        const double minEdge = std::min(boxLengths[0], std::min(boxLengths[1], boxLengths[2]));
        if (cutoff > 0.5 * minEdge)
            throw std::invalid_argument("WeightedLJKernel::compute: cutoff " + std::to_string(cutoff) +
                                        " nm exceeds half the smallest box edge " + std::to_string(minEdge) + " nm");

        bool need = !valid || n != N || boxLengths[0] != box[0] || boxLengths[1] != box[1] || boxLengths[2] != box[2];
        const double invL[3] = {1.0 / boxLengths[0], 1.0 / boxLengths[1], 1.0 / boxLengths[2]};

        // Phase A: validate, refresh positions/weights of listed particles, max displacement, and
        // collect the active-set changes since the last build:
        //   "leavers" (listed, now w == 0) keep their slot with weight 0 and their last position, so
        //     their list pairs contribute exactly zero; their force entries are not touched;
        //   "extras" (active now, not listed) get their pairs from a cell search at every call.
        // Many changes trigger a rebuild instead.
        for (int t = 0; t < numThreads; ++t) {
            acc[t].changed = 0;
            acc[t].invalidWeight = 0;
            acc[t].invalidPos = 0;
            acc[t].maxDisp2 = 0.0;
            tlExtra[t].clear();
        }
        const bool haveList = !need;
        auto phaseA = [&](int t) {
            const int i0 = (int)((long long)n * t / numThreads), i1 = (int)((long long)n * (t + 1) / numThreads);
            int leavers = 0, badW = 0, badP = 0;
            double md2 = 0.0;
            std::vector<int>& ext = tlExtra[t];
            const double L0 = boxLengths[0], L1 = boxLengths[1], L2 = boxLengths[2];
            for (int i = i0; i < i1; ++i) {
                const double w = weights[i];
                if (!(w >= 0.0 && w <= 1.0)) badW = 1;
                const bool active = w > 0.0;
                if (active) {
                    const OpenMM::Vec3& r = positions[i];
                    if (!(std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]))) {
                        badP = 1;
                        continue;
                    }
                    if (!haveList) continue;
                    const int s = slot[i];
                    if (s < 0) {
                        ext.push_back(i);  // capacity is kept between calls
                        continue;
                    }
                    double* p = &pos4[4 * (size_t)s];
                    p[0] = r[0];
                    p[1] = r[1];
                    p[2] = r[2];
                    p[3] = w;
                    const double* q = &ref4[4 * (size_t)s];
                    const double dx = minImageAny(p[0] - q[0], L0, invL[0]);
                    const double dy = minImageAny(p[1] - q[1], L1, invL[1]);
                    const double dz = minImageAny(p[2] - q[2], L2, invL[2]);
                    md2 = std::max(md2, dx * dx + dy * dy + dz * dz);
                } else if (haveList && slot[i] >= 0) {
                    pos4[4 * (size_t)slot[i] + 3] = 0.0;
                    ++leavers;
                }
            }
            acc[t].changed = leavers;
            acc[t].invalidWeight = badW;
            acc[t].invalidPos = badP;
            acc[t].maxDisp2 = md2;
        };
        pool->run(phaseA);
        double md2 = 0.0;
        int leavers = 0;
        extraOrig.clear();
        for (int t = 0; t < numThreads; ++t) {
            if (acc[t].invalidWeight)
                throw std::invalid_argument("WeightedLJKernel::compute: weights must lie in [0, 1]");
            if (acc[t].invalidPos)
                throw std::invalid_argument("WeightedLJKernel::compute: non-finite position of an active particle");
            leavers += acc[t].changed;
            md2 = std::max(md2, acc[t].maxDisp2);
            extraOrig.insert(extraOrig.end(), tlExtra[t].begin(), tlExtra[t].end());
        }
        const double half = 0.5 * skin;
        if (md2 > half * half) need = true;
        const int E = (int)extraOrig.size();
        if (E > maxExtras() || leavers > Na / 4 + 16) need = true;
        if (need) {
            valid = false;
            box[0] = boxLengths[0];
            box[1] = boxLengths[1];
            box[2] = boxLengths[2];
            rebuild(positions, weights);
            listPairs = 0;
            for (int t = 0; t < numThreads; ++t) listPairs += (long long)acc[t].out[7];
            extraOrig.clear();
            leavers = 0;
        }
        numExtra = (int)extraOrig.size();
        numLeavers = leavers;
        if (Na + numExtra == 0) {
            if (virial) std::fill(virial, virial + 9, 0.0);
            return 0.0;
        }
        const int nslots = Na + 1 + numExtra;  // sorted particles, dummy, extras
        fbuf[0].reserve(4 * (size_t)nslots);

        // Phase B: pair forces into per-thread buffers.
        PairArgs pa;
        pa.pos4 = pos4.data();
        pa.nbStart = nbStart.data();
        pa.nbList = nbList.data();
        pa.Lx = box[0];
        pa.Ly = box[1];
        pa.Lz = box[2];
        pa.iLx = 1.0 / box[0];
        pa.iLy = 1.0 / box[1];
        pa.iLz = 1.0 / box[2];
        pa.rc2 = rc2;
        pa.sig2 = sig2;
        pa.c48 = c48;
        pa.c24 = c24;
        pa.c4 = c4;
        pa.uc = uc;
        pa.tiny = tiny;
        pa.rcap = rcap;
        pa.rcap2 = rcap2;
        pa.fcap = fcap;
        const bool vir = virial != nullptr;
        const bool avx2 = haveAVX2();
        auto phaseB = [&](int t) {
            double* fb = fbuf[t].data();
            const int b = part[t];
            const int e = (t == 0) ? nslots : Na + 1;
            std::memset(fb + 4 * (size_t)b, 0, 4 * sizeof(double) * (size_t)(e - b));
            double* out = acc[t].out;
            for (int q = 0; q < 7; ++q) out[q] = 0.0;
#ifdef WLJ_X86
            if (avx2)
                pairAVX2(pa, b, part[t + 1], fb, out, vir);
            else
#endif
                pairDefault(pa, b, part[t + 1], fb, out, vir);
        };
        pool->run(phaseB);

        // Extras (entered the active set since the last build): cell search, on the caller thread,
        // into thread 0's buffer (slots Na+1+e).
        double extraOut[7] = {0, 0, 0, 0, 0, 0, 0};
        if (numExtra > 0) computeExtras(positions, weights, fbuf[0].data(), extraOut, vir);

        // Phase C: reduce buffers in thread order and add into the caller's forces; listed particles
        // with w == 0 now (leavers) are skipped, their contributions are exactly zero anyway.
        auto phaseC = [&](int t) {
            const int k0 = (int)((long long)Na * t / numThreads), k1 = (int)((long long)Na * (t + 1) / numThreads);
            for (int k = k0; k < k1; ++k) {
                const int i = orig[k];
                if (numLeavers > 0 && weights[i] == 0.0) continue;
                double fx = 0.0, fy = 0.0, fz = 0.0;
                for (int s = 0; s < numThreads && part[s] <= k; ++s) {
                    const double* f = fbuf[s].data() + 4 * (size_t)k;
                    fx += f[0];
                    fy += f[1];
                    fz += f[2];
                }
                OpenMM::Vec3& F = forces[i];
                F[0] += fx;
                F[1] += fy;
                F[2] += fz;
            }
        };
        pool->run(phaseC);
        for (int e = 0; e < numExtra; ++e) {
            const double* f = fbuf[0].data() + 4 * (size_t)(Na + 1 + e);
            OpenMM::Vec3& F = forces[extraOrig[e]];
            F[0] += f[0];
            F[1] += f[1];
            F[2] += f[2];
        }
        acc[0].out[0] += extraOut[0];
        if (vir)
            for (int q = 1; q < 7; ++q) acc[0].out[q] += extraOut[q];

        double energy = 0.0;
        double v[6] = {0, 0, 0, 0, 0, 0};
        for (int t = 0; t < numThreads; ++t) {
            energy += acc[t].out[0];
            if (vir)
                for (int q = 0; q < 6; ++q) v[q] += acc[t].out[1 + q];
        }
        if (vir) {
            virial[0] = v[0];
            virial[1] = v[1];
            virial[2] = v[2];
            virial[3] = v[1];
            virial[4] = v[3];
            virial[5] = v[4];
            virial[6] = v[2];
            virial[7] = v[4];
            virial[8] = v[5];
        }
        return energy;
    }
};

// ================================================================================================
WeightedLJKernel::WeightedLJKernel(double sigma, double epsilon, double cutoff, double skin, int numThreads)
    : impl(new Impl(sigma, epsilon, cutoff, skin, numThreads)) {}

WeightedLJKernel::~WeightedLJKernel() = default;
WeightedLJKernel::WeightedLJKernel(WeightedLJKernel&&) noexcept = default;
WeightedLJKernel& WeightedLJKernel::operator=(WeightedLJKernel&&) noexcept = default;

double WeightedLJKernel::compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                                 const OpenMM::Vec3& boxLengths, std::vector<OpenMM::Vec3>& forces, double* virial) {
    return impl->compute(positions, weights, boxLengths, forces, virial);
}

void WeightedLJKernel::setCapDistance(double capDistance) {
    if (!(capDistance >= 0.0) || !(capDistance < impl->cutoff))
        throw std::invalid_argument("WeightedLJKernel: cap distance must be in [0, cutoff)");
    impl->rcap = capDistance;
    impl->rcap2 = capDistance * capDistance;
    if (capDistance > 0.0) {
        const double s6 = std::pow(impl->sig2 / impl->rcap2, 3);
        impl->fcap = impl->c24 * (2.0 * s6 * s6 - s6) / capDistance;  // |F_LJ(rcap)|
    } else {
        impl->fcap = 0.0;
    }
}

double WeightedLJKernel::getCapDistance() const { return impl->rcap; }

void WeightedLJKernel::setNumThreads(int numThreads) { impl->setThreads(numThreads); impl->valid = false; }
int WeightedLJKernel::getNumThreads() const { return impl->numThreads; }
long long WeightedLJKernel::getNumRebuilds() const { return impl->rebuilds; }
int WeightedLJKernel::getNumActive() const { return impl->Na - impl->numLeavers + impl->numExtra; }
int WeightedLJKernel::getNumUnlisted() const { return impl->numExtra; }
long long WeightedLJKernel::getNumListPairs() const { return impl->listPairs; }
int WeightedLJKernel::getCellMode() const { return impl->cellMode; }
void WeightedLJKernel::forceRebuild() { impl->valid = false; }
bool WeightedLJKernel::usesAVX2() { return haveAVX2(); }

} // namespace OpenMMMPC
