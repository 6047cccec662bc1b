#ifndef OPENMM_MPC_LJ_VECTOR_H_
#define OPENMM_MPC_LJ_VECTOR_H_

// Storage and 4-wide vector helpers shared by the neighbour list (LJNeighbourList.cpp), the pair
// loop (LJPairLoop.cpp) and the rest of WeightedLJKernel.

// The 32-byte vector helpers are static and always inlined, so no vector crosses a call ABI;
// silence GCC's note about the AVX calling convention in the baseline build.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define WLJ_X86 1
#endif

namespace OpenMMMPC {
namespace lj {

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

typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

static inline __attribute__((always_inline)) v4d splat(double a) { return v4d{a, a, a, a}; }

static inline __attribute__((always_inline)) v4d load4(const double* p) {
    v4d r;
    std::memcpy(&r, p, sizeof(r));
    return r;
}

static inline __attribute__((always_inline)) void store4(double* p, const v4d& v) { std::memcpy(p, &v, sizeof(v)); }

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

} // namespace lj
} // namespace OpenMMMPC

#endif
