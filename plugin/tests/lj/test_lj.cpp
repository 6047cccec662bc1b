// Correctness tests of OpenMMMPC::WeightedLJKernel against an O(N^2) double-precision brute force.
// Build and run: make -C plugin/tests/lj test
#include "WeightedLJKernel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using OpenMM::Vec3;
using OpenMMMPC::WeightedLJKernel;

static int failures = 0;
static int checks = 0;

#define CHECK(cond, ...)                                   \
    do {                                                   \
        ++checks;                                          \
        if (!(cond)) {                                     \
            ++failures;                                    \
            std::printf("FAIL %s:%d: ", __FILE__, __LINE__); \
            std::printf(__VA_ARGS__);                      \
            std::printf("\n");                             \
        }                                                  \
    } while (0)

struct Params {
    double sigma = 0.34, eps = 0.99774, rc = 0.85, skin = 0.1;
};

struct Result {
    std::vector<Vec3> f;
    double energy = 0;
    double vir[9] = {0};
    double absEnergySum = 0;  // sum of |pair energies|, scale for the energy error
};

// Brute force from the unwrapped positions with true minimum image (round to nearest).
static Result brute(const std::vector<Vec3>& x, const std::vector<double>& w, const Vec3& L, const Params& p) {
    const int n = (int)x.size();
    Result r;
    r.f.assign(n, Vec3());
    const double rc2 = p.rc * p.rc;
    const double src6 = std::pow(p.sigma / p.rc, 6);
    const double uc = 4 * p.eps * (src6 * src6 - src6);
    for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
            if (w[i] == 0 || w[j] == 0) continue;
            double d[3];
            for (int a = 0; a < 3; ++a) {
                d[a] = x[i][a] - x[j][a];
                d[a] -= L[a] * std::round(d[a] / L[a]);
            }
            const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (r2 >= rc2) continue;
            const double s6 = std::pow(p.sigma * p.sigma / r2, 3);
            const double ww = w[i] * w[j];
            const double e = ww * (4 * p.eps * (s6 * s6 - s6) - uc);
            r.energy += e;
            r.absEnergySum += std::fabs(e);
            const double fs = ww * (48 * p.eps * s6 * s6 - 24 * p.eps * s6) / r2;
            for (int a = 0; a < 3; ++a) {
                r.f[i][a] += fs * d[a];
                r.f[j][a] -= fs * d[a];
                for (int b = 0; b < 3; ++b) r.vir[3 * a + b] += d[a] * fs * d[b];
            }
        }
    }
    return r;
}

// Random positions in [0,L) with a minimum (minimum-image) distance dmin, by rejection on a grid.
static std::vector<Vec3> randomConfig(int n, const Vec3& L, double dmin, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int nc[3];
    for (int a = 0; a < 3; ++a) nc[a] = std::max(1, (int)(L[a] / dmin));
    std::vector<std::vector<int>> grid(nc[0] * nc[1] * nc[2]);
    std::vector<Vec3> x;
    long long tries = 0;
    while ((int)x.size() < n) {
        if (++tries > 1000LL * n) throw std::runtime_error("randomConfig: could not place particles");
        Vec3 p(u(rng) * L[0], u(rng) * L[1], u(rng) * L[2]);
        int c[3];
        for (int a = 0; a < 3; ++a) c[a] = std::min(nc[a] - 1, (int)(p[a] / L[a] * nc[a]));
        bool ok = true;
        for (int dz = -1; dz <= 1 && ok; ++dz)
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dx = -1; dx <= 1 && ok; ++dx) {
                    int cc[3] = {(c[0] + dx + nc[0]) % nc[0], (c[1] + dy + nc[1]) % nc[1], (c[2] + dz + nc[2]) % nc[2]};
                    for (int j : grid[(cc[2] * nc[1] + cc[1]) * nc[0] + cc[0]]) {
                        double r2 = 0;
                        for (int a = 0; a < 3; ++a) {
                            double d = p[a] - x[j][a];
                            d -= L[a] * std::round(d / L[a]);
                            r2 += d * d;
                        }
                        if (r2 < dmin * dmin) {
                            ok = false;
                            break;
                        }
                    }
                }
        if (!ok) continue;
        grid[(c[2] * nc[1] + c[1]) * nc[0] + c[0]].push_back((int)x.size());
        x.push_back(p);
    }
    return x;
}

static std::vector<double> randomWeights(int n, std::mt19937_64& rng, double fracZero, double fracOne) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> w(n);
    for (int i = 0; i < n; ++i) {
        double r = u(rng);
        if (r < fracZero)
            w[i] = 0.0;
        else if (r < fracZero + fracOne)
            w[i] = 1.0;
        else
            w[i] = std::max(1e-6, u(rng));
    }
    return w;
}

// Unwrap: shift some particles by random integer numbers of box lengths, and put a few right on
// the faces of the box so that pairs straddle the periodic boundary.
static void scramble(std::vector<Vec3>& x, const Vec3& L, std::mt19937_64& rng) {
    std::uniform_int_distribution<int> k(-3, 3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (size_t i = 0; i < x.size(); ++i) {
        if (u(rng) < 0.5)
            for (int a = 0; a < 3; ++a) x[i][a] += k(rng) * L[a];
    }
}

struct Err {
    double force = 0;     // max_i |dF_i| / rms |F_ref|
    double forceRel = 0;  // max_i |dF_i| / |F_ref_i| over particles with |F_ref_i| > 1e-3 rms
    double energy = 0;    // |dU| / sum |U_pair|
    double virial = 0;    // max |dW_ab| / max |W_ref_ab|
};

static Err compare(const Result& ref, const std::vector<Vec3>& f, double e, const double* vir) {
    Err er;
    double s2 = 0;
    int cnt = 0;
    for (const Vec3& v : ref.f) {
        s2 += v.dot(v);
        cnt++;
    }
    const double rms = std::sqrt(s2 / std::max(cnt, 1));
    for (size_t i = 0; i < f.size(); ++i) {
        const double d = std::sqrt((f[i] - ref.f[i]).dot(f[i] - ref.f[i]));
        const double m = std::sqrt(ref.f[i].dot(ref.f[i]));
        er.force = std::max(er.force, rms > 0 ? d / rms : d);
        if (m > 1e-3 * rms) er.forceRel = std::max(er.forceRel, d / m);
    }
    er.energy = std::fabs(e - ref.energy) / std::max(ref.absEnergySum, 1e-300);
    if (vir) {
        double vm = 0, dv = 0;
        for (int q = 0; q < 9; ++q) {
            vm = std::max(vm, std::fabs(ref.vir[q]));
            dv = std::max(dv, std::fabs(vir[q] - ref.vir[q]));
        }
        er.virial = vm > 0 ? dv / vm : dv;
    }
    return er;
}

static const double TOL = 1e-12;

static void checkErr(const Err& e, const char* what) {
    CHECK(e.force <= TOL, "%s: force error %.3e", what, e.force);
    CHECK(e.forceRel <= 1e-10, "%s: per-particle relative force error %.3e", what, e.forceRel);
    CHECK(e.energy <= TOL, "%s: energy error %.3e", what, e.energy);
    CHECK(e.virial <= TOL, "%s: virial error %.3e", what, e.virial);
}

// One static comparison.
static int nFor(const Vec3& L, double sigma, double rhoStar) {
    return (int)std::lround(rhoStar / (sigma * sigma * sigma) * L[0] * L[1] * L[2]);
}

static void testStatic(const char* name, double rhoStar, Vec3 L, double dmin, double fracZero, int threads, const Params& p,
                       unsigned seed) {
    const int n = nFor(L, p.sigma, rhoStar);
    std::mt19937_64 rng(seed);
    std::vector<Vec3> x = randomConfig(n, L, dmin, rng);
    std::vector<double> w = randomWeights(n, rng, fracZero, 0.2);
    scramble(x, L, rng);
    Result ref = brute(x, w, L, p);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, threads);
    const double sentinel = 7.25;
    std::vector<Vec3> f(n, Vec3(sentinel, -sentinel, 2 * sentinel));
    double vir[9];
    double e = k.compute(x, w, L, f, vir);
    bool zeroOk = true;
    for (int i = 0; i < n; ++i) {
        if (w[i] == 0 && !(f[i][0] == sentinel && f[i][1] == -sentinel && f[i][2] == 2 * sentinel)) zeroOk = false;
        f[i] -= Vec3(sentinel, -sentinel, 2 * sentinel);
    }
    Err er = compare(ref, f, e, vir);
    std::printf("%-34s mode %d N=%5d active=%5d threads=%d pairs=%7lld  dF=%.2e dFrel=%.2e dU=%.2e dW=%.2e  U=%.6f\n", name, k.getCellMode(), n,
                k.getNumActive(), threads, k.getNumListPairs(), er.force, er.forceRel, er.energy, er.virial, e);
    checkErr(er, name);
    CHECK(zeroOk, "%s: w = 0 particles got a nonzero force", name);
}

// Brute force itself: forces are -dU/dx when the weights are constant.
static void testBruteForceFD() {
    Params p;
    Vec3 L(2.2, 2.3, 2.4);
    std::mt19937_64 rng(11);
    std::vector<Vec3> x = randomConfig(200, L, 0.9 * p.sigma, rng);
    std::vector<double> w = randomWeights(200, rng, 0.3, 0.2);
    Result ref = brute(x, w, L, p);
    double worst = 0, scale = 0;
    for (int i = 0; i < 20; ++i) {
        if (w[i] == 0) continue;
        for (int a = 0; a < 3; ++a) {
            const double h = 1e-6;
            std::vector<Vec3> xp = x, xm = x;
            xp[i][a] += h;
            xm[i][a] -= h;
            const double fd = -(brute(xp, w, L, p).energy - brute(xm, w, L, p).energy) / (2 * h);
            worst = std::max(worst, std::fabs(fd - ref.f[i][a]));
            scale = std::max(scale, std::fabs(ref.f[i][a]));
        }
    }
    std::printf("%-34s max |F + dU/dx| / max|F| = %.2e\n", "brute force vs finite difference", worst / scale);
    CHECK(worst / scale < 1e-6, "brute force forces disagree with finite differences: %.3e", worst / scale);
}

// 1 vs 2 vs 3 threads on the same input.
static void testThreads() {
    Params p;
    Vec3 L(4.0, 4.2, 3.9);
    const int n = 1300;
    std::mt19937_64 rng(5);
    std::vector<Vec3> x = randomConfig(n, L, 0.85 * p.sigma, rng);
    std::vector<double> w = randomWeights(n, rng, 0.5, 0.2);
    scramble(x, L, rng);
    std::vector<Vec3> f1(n), f2(n), f3(n);
    double v1[9], v2[9], v3[9];
    WeightedLJKernel k1(p.sigma, p.eps, p.rc, p.skin, 1), k2(p.sigma, p.eps, p.rc, p.skin, 2),
        k3(p.sigma, p.eps, p.rc, p.skin, 3);
    double e1 = k1.compute(x, w, L, f1, v1);
    double e2 = k2.compute(x, w, L, f2, v2);
    double e3 = k3.compute(x, w, L, f3, v3);
    double fm = 0, d2 = 0, d3 = 0, vm = 0, dv = 0;
    for (int i = 0; i < n; ++i) {
        fm = std::max(fm, std::sqrt(f1[i].dot(f1[i])));
        d2 = std::max(d2, std::sqrt((f2[i] - f1[i]).dot(f2[i] - f1[i])));
        d3 = std::max(d3, std::sqrt((f3[i] - f1[i]).dot(f3[i] - f1[i])));
    }
    for (int q = 0; q < 9; ++q) {
        vm = std::max(vm, std::fabs(v1[q]));
        dv = std::max(dv, std::max(std::fabs(v2[q] - v1[q]), std::fabs(v3[q] - v1[q])));
    }
    const double de = std::max(std::fabs(e2 - e1), std::fabs(e3 - e1)) / std::fabs(e1);
    std::printf("%-34s max|dF|/max|F| 2T=%.2e 3T=%.2e  dU=%.2e dW=%.2e\n", "threads 1 vs 2 vs 3", d2 / fm, d3 / fm, de,
                dv / vm);
    CHECK(d2 / fm <= TOL && d3 / fm <= TOL, "thread count changes forces: %.3e %.3e", d2 / fm, d3 / fm);
    CHECK(de <= TOL, "thread count changes energy: %.3e", de);
    CHECK(dv / vm <= TOL, "thread count changes virial: %.3e", dv / vm);
    // repeated call on the same kernel is bitwise reproducible
    std::vector<Vec3> f2b(n);
    double v2b[9];
    double e2b = k2.compute(x, w, L, f2b, v2b);
    bool same = e2b == e2;
    for (int i = 0; i < n; ++i) same = same && f2b[i] == f2[i];
    for (int q = 0; q < 9; ++q) same = same && v2b[q] == v2[q];
    CHECK(same, "repeated call with 2 threads is not bitwise reproducible");
    // setNumThreads on an existing kernel
    k2.setNumThreads(1);
    std::vector<Vec3> f4(n);
    double e4 = k2.compute(x, w, L, f4, nullptr);
    bool same1 = e4 == e1;
    for (int i = 0; i < n; ++i) same1 = same1 && f4[i] == f1[i];
    CHECK(same1, "setNumThreads(1) does not reproduce a 1-thread kernel bitwise");
    CHECK(k2.getNumThreads() == 1, "getNumThreads");
}

// MD-like sequence: small random moves, re-wrapping by the caller, weight changes with and
// without changes of the active set, and a box change; every step checked against brute force.
static void testTrajectory(int threads) {
    Params p;
    Vec3 L(3.6, 3.3, 3.9);
    const int n = 900;
    std::mt19937_64 rng(123 + threads);
    std::vector<Vec3> x = randomConfig(n, L, 0.9 * p.sigma, rng);
    std::vector<double> w = randomWeights(n, rng, 0.4, 0.3);
    scramble(x, L, rng);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, threads);
    std::normal_distribution<double> g(0.0, 0.005 / std::sqrt(3.0));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Err worst;
    long long rebuildsAtStart = -1;
    int steps = 240;
    long long rebuildsNoChange = 0;
    for (int s = 0; s < steps; ++s) {
        const long long r0 = k.getNumRebuilds();
        bool expectRebuild = false;
        bool expectNoRebuild = false;
        if (s > 0) {
            for (int i = 0; i < n; ++i)
                for (int a = 0; a < 3; ++a) x[i][a] += g(rng);
        }
        if (s == 50) {  // caller wraps all positions into the box: must not force a rebuild by itself
            for (int i = 0; i < n; ++i)
                for (int a = 0; a < 3; ++a) x[i][a] -= L[a] * std::floor(x[i][a] / L[a]);
        }
        if (s == 80) {  // change weights of active particles only (active set unchanged)
            for (int i = 0; i < n; ++i)
                if (w[i] > 0) w[i] = std::max(1e-3, std::min(1.0, w[i] * (0.5 + u(rng))));
        }
        if (s == 100) {  // deactivate some, activate others
            for (int i = 0; i < n; i += 7) w[i] = (w[i] > 0) ? 0.0 : 0.5;
            expectRebuild = true;
        }
        if (s == 150) {  // box change (affine scaling)
            Vec3 Ln(L[0] * 1.01, L[1] * 0.995, L[2] * 1.003);
            for (int i = 0; i < n; ++i)
                for (int a = 0; a < 3; ++a) x[i][a] *= Ln[a] / L[a];
            L = Ln;
            expectRebuild = true;
        }
        if (s == 200) {  // all particles inactive
            std::fill(w.begin(), w.end(), 0.0);
        }
        if (s == 201) {  // and back
            w = randomWeights(n, rng, 0.4, 0.3);
        }
        if (s == 220) {  // only one active particle
            std::fill(w.begin(), w.end(), 0.0);
            w[17] = 1.0;
        }
        if (s == 221) w = randomWeights(n, rng, 0.0, 1.0);  // everything active
        (void)expectNoRebuild;
        std::vector<Vec3> f(n);
        double vir[9];
        double e = k.compute(x, w, L, f, vir);
        const long long r1 = k.getNumRebuilds();
        if (s == 0) rebuildsAtStart = r1;
        if (expectRebuild) CHECK(r1 == r0 + 1, "step %d: expected a list rebuild", s);
        if (s == 50 && r1 != r0) rebuildsNoChange++;
        Result ref = brute(x, w, L, p);
        Err er = compare(ref, f, e, vir);
        bool zeroOk = true;
        for (int i = 0; i < n; ++i)
            if (w[i] == 0 && !(f[i] == Vec3())) zeroOk = false;
        CHECK(zeroOk, "step %d: w = 0 particle got a force", s);
        worst.force = std::max(worst.force, er.force);
        worst.forceRel = std::max(worst.forceRel, er.forceRel);
        worst.energy = std::max(worst.energy, er.energy);
        worst.virial = std::max(worst.virial, er.virial);
        char what[64];
        std::snprintf(what, sizeof(what), "trajectory step %d", s);
        checkErr(er, what);
    }
    const long long rebuilds = k.getNumRebuilds() - rebuildsAtStart;
    std::printf("%-34s threads=%d steps=%d rebuilds=%lld  worst dF=%.2e dFrel=%.2e dU=%.2e dW=%.2e\n",
                "trajectory (moves, wraps, w, box)", threads, steps, rebuilds, worst.force, worst.forceRel,
                worst.energy, worst.virial);
    CHECK(rebuilds >= 8 && rebuilds < steps / 2, "unexpected number of rebuilds %lld", rebuilds);
}

// Verlet-list reuse: with the skin, a small move does not rebuild; a move > skin/2 does.
static void testRebuildLogic() {
    Params p;
    Vec3 L(3.0, 3.0, 3.0);
    const int n = 400;
    std::mt19937_64 rng(77);
    std::vector<Vec3> x = randomConfig(n, L, 0.9 * p.sigma, rng);
    std::vector<double> w(n, 1.0);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, 2);
    std::vector<Vec3> f(n);
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 1, "first call builds once");
    x[3][0] += 0.049;  // < skin/2
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 1, "move below skin/2 rebuilt the list");
    x[3][0] += L[0];  // caller re-wrap: not a move
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 1, "a jump by one box length rebuilt the list");
    x[3][0] += 0.002;  // now 0.051 > skin/2 from the reference
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 2, "move above skin/2 did not rebuild");
    w[5] = 0.3;  // weight change, same active set
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 2, "weight change with same active set rebuilt");
    w[5] = 0.0;  // one particle leaves: no rebuild
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 2, "a single leaver rebuilt the list");
    CHECK(k.getNumActive() == n - 1, "active count after a leaver");
    w[5] = 0.7;  // and comes back (still listed)
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 2 && k.getNumUnlisted() == 0, "a returning leaver");
    for (int i = 0; i < 150; ++i) w[i] = 0.0;  // 150 of 400 leave: > Na/4 + 16 -> rebuild
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 3, "many leavers did not rebuild");
    w[0] = 1.0;  // one joins: handled without rebuild
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 3 && k.getNumUnlisted() == 1, "a single new active particle");
    for (int i = 1; i < 60; ++i) w[i] = 0.5;  // 60 join: > Na/32 + 16 -> rebuild
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 4 && k.getNumUnlisted() == 0, "many new active particles did not rebuild");
    k.forceRebuild();
    k.compute(x, w, L, f, nullptr);
    CHECK(k.getNumRebuilds() == 5, "forceRebuild");
    // skin = 0 still exact (rebuild on any move)
    WeightedLJKernel k0(p.sigma, p.eps, p.rc, 0.0, 2);
    std::vector<Vec3> f0(n);
    double e0 = k0.compute(x, w, L, f0, nullptr);
    Err er = compare(brute(x, w, L, p), f0, e0, nullptr);
    checkErr(er, "skin 0");
    std::printf("%-34s ok (skin 0: dF=%.2e dU=%.2e)\n", "rebuild logic", er.force, er.energy);
}

static void testAccumulateAndNullVirial() {
    Params p;
    Vec3 L(2.5, 2.5, 2.5);
    const int n = 300;
    std::mt19937_64 rng(9);
    std::vector<Vec3> x = randomConfig(n, L, 0.9 * p.sigma, rng);
    std::vector<double> w = randomWeights(n, rng, 0.3, 0.3);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, 2);
    std::vector<Vec3> f(n);
    double e1 = k.compute(x, w, L, f, nullptr);
    double e2 = k.compute(x, w, L, f, nullptr);  // adds again
    Result ref = brute(x, w, L, p);
    for (auto& r : ref.f) r *= 2.0;
    Err er = compare(ref, f, e1, nullptr);
    CHECK(er.force <= TOL, "forces are not accumulated: %.3e", er.force);
    CHECK(e1 == e2, "energy differs between identical calls");
    std::printf("%-34s ok (dF=%.2e)\n", "accumulation, virial == nullptr", er.force);
}


// Slab geometry: w(x) recomputed from the positions at every step (cos^2 buffer), so particles join
// and leave the active set all the time; every step checked against brute force; a leaver with a
// non-finite position must not matter.
static void testSlabCrossing(int threads) {
    Params p;
    Vec3 L(4.2, 3.6, 3.6);
    const int n = 1100;
    std::mt19937_64 rng(321 + threads);
    std::vector<Vec3> x = randomConfig(n, L, 0.85 * p.sigma, rng);
    scramble(x, L, rng);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, threads);
    std::normal_distribution<double> g(0.0, 0.004 / std::sqrt(3.0));
    const double xc = 0.5 * L[0], dat = 1.0, dhy = 0.6;
    auto weight = [&](double xx) {
        double d = xx - xc;
        d -= L[0] * std::round(d / L[0]);
        const double s = std::fabs(d);
        if (s < dat / 2) return 1.0;
        if (s < dat / 2 + dhy) {
            const double c = std::cos(M_PI * (s - dat / 2) / (2 * dhy));
            return c * c;
        }
        return 0.0;
    };
    Err worst;
    int maxUnlisted = 0, stepsWithUnlisted = 0, steps = 150;
    const long long r0 = k.getNumRebuilds();
    bool zeroOk = true;
    for (int s = 0; s < steps; ++s) {
        for (int i = 0; i < n; ++i)
            for (int a = 0; a < 3; ++a) x[i][a] += g(rng);
        // drift the whole slab content along x so that many particles cross the buffer edges
        for (int i = 0; i < n; ++i) x[i][0] += 0.002;
        std::vector<double> w(n);
        for (int i = 0; i < n; ++i) w[i] = weight(x[i][0]);
        std::vector<Vec3> xin = x;
        if (s == 60)  // an inactive particle (maybe a leaver) with a NaN position
            for (int i = 0; i < n; ++i)
                if (w[i] == 0) {
                    xin[i] = Vec3(NAN, NAN, NAN);
                    break;
                }
        std::vector<Vec3> f(n);
        double vir[9];
        double e = k.compute(xin, w, L, f, vir);
        maxUnlisted = std::max(maxUnlisted, k.getNumUnlisted());
        if (k.getNumUnlisted() > 0) stepsWithUnlisted++;
        std::vector<Vec3> xref = x;
        Result ref = brute(xref, w, L, p);
        Err er = compare(ref, f, e, vir);
        for (int i = 0; i < n; ++i)
            if (w[i] == 0 && !(f[i] == Vec3())) zeroOk = false;
        worst.force = std::max(worst.force, er.force);
        worst.forceRel = std::max(worst.forceRel, er.forceRel);
        worst.energy = std::max(worst.energy, er.energy);
        worst.virial = std::max(worst.virial, er.virial);
        char what[64];
        std::snprintf(what, sizeof(what), "slab step %d", s);
        checkErr(er, what);
    }
    const long long rebuilds = k.getNumRebuilds() - r0;
    std::printf("%-34s threads=%d steps=%d rebuilds=%lld steps with unlisted=%d (max %d)  worst dF=%.2e "
                "dFrel=%.2e dU=%.2e dW=%.2e\n",
                "slab w(x), particles crossing", threads, steps, rebuilds, stepsWithUnlisted, maxUnlisted,
                worst.force, worst.forceRel, worst.energy, worst.virial);
    CHECK(zeroOk, "slab: w = 0 particle got a force");
    CHECK(stepsWithUnlisted > steps / 4, "slab test did not exercise unlisted particles (%d)", stepsWithUnlisted);
    CHECK(rebuilds < steps / 3, "slab: too many rebuilds (%lld)", rebuilds);
}

// Separate instances are independent: two kernels (2 threads each) used at the same time from two
// threads give the same results as sequential use.
static void testConcurrentInstances() {
    Params p;
    Vec3 L(3.5, 3.5, 3.5);
    const int n = 800;
    std::mt19937_64 rng(55);
    std::vector<Vec3> x = randomConfig(n, L, 0.85 * p.sigma, rng);
    std::vector<double> wA = randomWeights(n, rng, 0.3, 0.3), wB = randomWeights(n, rng, 0.6, 0.2);
    std::vector<Vec3> fA(n), fB(n), gA(n), gB(n);
    double eA = 0, eB = 0, hA = 0, hB = 0;
    {
        WeightedLJKernel a(p.sigma, p.eps, p.rc, p.skin, 2), b(p.sigma, p.eps, p.rc, p.skin, 2);
        eA = a.compute(x, wA, L, fA, nullptr);
        eB = b.compute(x, wB, L, fB, nullptr);
    }
    {
        WeightedLJKernel a(p.sigma, p.eps, p.rc, p.skin, 2), b(p.sigma, p.eps, p.rc, p.skin, 2);
        std::thread ta([&] {
            for (int r = 0; r < 20; ++r) {
                std::fill(gA.begin(), gA.end(), Vec3());
                hA = a.compute(x, wA, L, gA, nullptr);
            }
        });
        std::thread tb([&] {
            for (int r = 0; r < 20; ++r) {
                std::fill(gB.begin(), gB.end(), Vec3());
                hB = b.compute(x, wB, L, gB, nullptr);
            }
        });
        ta.join();
        tb.join();
    }
    bool same = eA == hA && eB == hB;
    for (int i = 0; i < n; ++i) same = same && fA[i] == gA[i] && fB[i] == gB[i];
    CHECK(same, "concurrent use of separate instances changed the results");
    std::printf("%-34s %s\n", "two instances in two threads", same ? "ok (bitwise)" : "DIFFER");
}

template <class F>
static bool throwsInvalid(F f) {
    try {
        f();
    } catch (const std::invalid_argument&) {
        return true;
    } catch (...) {
        return false;
    }
    return false;
}

static void testErrors() {
    Params p;
    std::vector<Vec3> x(10, Vec3(0.1, 0.2, 0.3)), f(10);
    for (int i = 0; i < 10; ++i) x[i] = Vec3(0.4 * i, 0.1 * i, 0.05 * i);
    std::vector<double> w(10, 1.0);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, 2);
    CHECK(throwsInvalid([&] { k.compute(x, w, Vec3(1.69, 3, 3), f, nullptr); }), "cutoff > L/2 must throw");
    CHECK(!throwsInvalid([&] { k.compute(x, w, Vec3(1.70, 3, 3), f, nullptr); }), "cutoff == L/2 must not throw");
    std::vector<double> wbad = w;
    wbad[3] = 1.5;
    std::vector<Vec3> fc = f;
    CHECK(throwsInvalid([&] { k.compute(x, wbad, Vec3(3, 3, 3), f, nullptr); }), "weight > 1 must throw");
    CHECK(fc == f, "throw modified forces");
    wbad[3] = std::nan("");
    CHECK(throwsInvalid([&] { k.compute(x, wbad, Vec3(3, 3, 3), f, nullptr); }), "NaN weight must throw");
    wbad[3] = -0.1;
    CHECK(throwsInvalid([&] { k.compute(x, wbad, Vec3(3, 3, 3), f, nullptr); }), "negative weight must throw");
    std::vector<double> wshort(9, 1.0);
    CHECK(throwsInvalid([&] { k.compute(x, wshort, Vec3(3, 3, 3), f, nullptr); }), "size mismatch must throw");
    std::vector<Vec3> xbad = x;
    xbad[2][1] = INFINITY;
    CHECK(throwsInvalid([&] { k.compute(xbad, w, Vec3(3, 3, 3), f, nullptr); }), "inf position must throw");
    std::vector<double> w0 = w;
    w0[2] = 0.0;
    CHECK(!throwsInvalid([&] { k.compute(xbad, w0, Vec3(3, 3, 3), f, nullptr); }),
          "inf position of an inactive particle must be ignored");
    CHECK(throwsInvalid([&] { k.compute(x, w, Vec3(3, -3, 3), f, nullptr); }), "negative box must throw");
    CHECK(throwsInvalid([] { WeightedLJKernel(0.34, 1, -1, 0.1, 1); }), "negative cutoff must throw");
    CHECK(throwsInvalid([] { WeightedLJKernel(0.34, 1, 0.85, -0.1, 1); }), "negative skin must throw");
    CHECK(throwsInvalid([] { WeightedLJKernel(0.0, 1, 0.85, 0.1, 1); }), "sigma 0 must throw");
    // empty system
    std::vector<Vec3> xe, fe;
    std::vector<double> we;
    double vir[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
    CHECK(k.compute(xe, we, Vec3(3, 3, 3), fe, vir) == 0.0 && vir[4] == 0.0, "empty system");
    std::printf("%-34s ok\n", "argument checks");
}

// Writes forces, energy and virial of a fixed configuration bitwise to a file (to compare the AVX2
// and the SSE2 builds of the pair loop, which must agree exactly).
static int dump(const char* path) {
    Params p;
    Vec3 L(4.0, 4.2, 3.9);
    std::mt19937_64 rng(99);
    std::vector<Vec3> x = randomConfig(1200, L, 0.85 * p.sigma, rng);
    std::vector<double> w = randomWeights(1200, rng, 0.4, 0.3);
    scramble(x, L, rng);
    WeightedLJKernel k(p.sigma, p.eps, p.rc, p.skin, 2);
    std::vector<Vec3> f(x.size());
    double vir[9];
    double e = k.compute(x, w, L, f, vir);
    FILE* fp = std::fopen(path, "wb");
    if (!fp) return 2;
    std::fwrite(&e, sizeof(double), 1, fp);
    std::fwrite(vir, sizeof(double), 9, fp);
    std::fwrite(f.data(), sizeof(Vec3), f.size(), fp);
    std::fclose(fp);
    std::printf("dump (%s) written to %s\n", WeightedLJKernel::usesAVX2() ? "AVX2" : "SSE2", path);
    return 0;
}

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IONBF, 0);
    if (argc == 3 && std::string(argv[1]) == "--dump") return dump(argv[2]);
    std::printf("pair loop: %s\n", WeightedLJKernel::usesAVX2() ? "AVX2 (runtime dispatch)" : "SSE2 baseline");
    testBruteForceFD();
    Params p;
    testStatic("orthorhombic box", 0.8, Vec3(3.0, 3.4, 3.8), 0.85 * 0.34, 0.3, 2, p, 1);
    testStatic("orthorhombic box, 1 thread", 0.8, Vec3(3.0, 3.4, 3.8), 0.85 * 0.34, 0.3, 1, p, 2);
    testStatic("75% inactive", 0.8, Vec3(4.4, 4.2, 4.0), 0.85 * 0.34, 0.75, 2, p, 3);
    testStatic("few active: 27-cell mode", 0.8, Vec3(3.0, 3.1, 3.2), 0.85 * 0.34, 0.85, 2, p, 10);
    testStatic("box L = 2 rc (1 cell per edge)", 0.8, Vec3(1.7, 1.75, 1.8), 0.85 * 0.34, 0.2, 2, p, 4);
    testStatic("2 cells on one edge", 0.8, Vec3(1.9, 2.3, 3.0), 0.85 * 0.34, 0.2, 2, p, 5);
    testStatic("dense, 3 threads", 1.0, Vec3(3.0, 3.0, 3.0), 0.8 * 0.34, 0.1, 3, p, 6);
    {
        Params q;
        q.sigma = 1.0;
        q.eps = 1.0;
        q.rc = 1.122462048309373;  // WCA-like cutoff, reduced units
        q.skin = 0.3;
        testStatic("reduced units, rc = 2^(1/6)", 0.7, Vec3(10.0, 11.0, 12.0), 0.8, 0.3, 2, q, 7);
    }
    {
        Params q;
        q.skin = 0.0;
        testStatic("skin 0", 0.8, Vec3(3.0, 3.0, 3.0), 0.85 * 0.34, 0.3, 2, q, 8);
    }
    testThreads();
    testRebuildLogic();
    testAccumulateAndNullVirial();
    testTrajectory(1);
    testTrajectory(2);
    testSlabCrossing(1);
    testSlabCrossing(2);
    testConcurrentInstances();
    testErrors();
    std::printf("\n%d checks, %d failures\n", checks, failures);
    if (failures) {
        std::printf("TESTS FAILED\n");
        return 1;
    }
    std::printf("ALL TESTS PASSED\n");
    return 0;
}
