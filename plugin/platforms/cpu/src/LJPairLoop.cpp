// The pair loop, written once with GCC vector extensions and compiled twice (AVX2 / baseline).

#include "LJPairLoop.h"
#include "LJVector.h"

namespace OpenMMMPC {
namespace lj {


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

bool haveAVX2() {
#ifdef WLJ_X86
    static const bool v = detectAVX2();
    return v;
#else
    return false;
#endif
}

void pairLoop(const PairArgs& args, int i0, int i1, double* fb, double* out, bool vir) {
#ifdef WLJ_X86
    if (haveAVX2()) {
        pairAVX2(args, i0, i1, fb, out, vir);
        return;
    }
#endif
    pairDefault(args, i0, i1, fb, out, vir);
}

} // namespace lj
} // namespace OpenMMMPC
