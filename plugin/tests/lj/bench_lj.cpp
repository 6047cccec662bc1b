// Benchmark of OpenMMMPC::WeightedLJKernel: argon LJ, rho* = 0.8, rc = 2.5 sigma, cubic box,
// random positions with minimum distance 0.9 sigma, MD-like random moves (rms 0.005 nm per call)
// between calls; ms per compute() including the amortised list rebuilds.
//
//   bench_lj [--n N] [--threads T] [--calls C] [--repeats R] [--skin s[,s2,...]]
//            [--write-config FILE]   (positions + forces for w = 1, read by bench_openmm.py)
#include "WeightedLJKernel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using OpenMM::Vec3;
using OpenMMMPC::WeightedLJKernel;

static const double SIGMA = 0.34, EPS = 0.99774;

static std::vector<Vec3> randomConfig(int n, double L, double dmin, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int nc = std::max(1, (int)(L / dmin));
    std::vector<std::vector<int>> grid(nc * nc * nc);
    std::vector<Vec3> x;
    x.reserve(n);
    long long tries = 0;
    while ((int)x.size() < n) {
        if (++tries > 10000LL * n) throw std::runtime_error("randomConfig: could not place particles");
        Vec3 p(u(rng) * L, u(rng) * L, u(rng) * L);
        int c[3];
        for (int a = 0; a < 3; ++a) c[a] = std::min(nc - 1, (int)(p[a] / L * nc));
        bool ok = true;
        for (int dz = -1; dz <= 1 && ok; ++dz)
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dx = -1; dx <= 1 && ok; ++dx) {
                    int cc[3] = {(c[0] + dx + nc) % nc, (c[1] + dy + nc) % nc, (c[2] + dz + nc) % nc};
                    for (int j : grid[(cc[2] * nc + cc[1]) * nc + cc[0]]) {
                        double r2 = 0;
                        for (int a = 0; a < 3; ++a) {
                            double d = p[a] - x[j][a];
                            d -= L * std::round(d / L);
                            r2 += d * d;
                        }
                        if (r2 < dmin * dmin) {
                            ok = false;
                            break;
                        }
                    }
                }
        if (!ok) continue;
        grid[(c[2] * nc + c[1]) * nc + c[0]].push_back((int)x.size());
        x.push_back(p);
    }
    return x;
}

struct Timing {
    double msPerCall;     // mean over the timed calls, rebuilds included
    double msFirst;       // first call (build from scratch + forces)
    long long rebuilds;   // during the timed calls
    long long pairs;      // list pairs at the end
    int active;
};

// slab weight function of the coupled box (atomistic width L/8, cos^2 hybrid layers L/16 wide), ~25% w > 0
static double slabWeight(double x, double L) {
    const double xc = 0.5 * L, dat = L / 8, dhy = L / 16;
    double d = x - xc;
    d -= L * std::round(d / L);
    const double s = std::fabs(d);
    if (s < dat / 2) return 1.0;
    if (s < dat / 2 + dhy) {
        const double c = std::cos(M_PI * (s - dat / 2) / (2 * dhy));
        return c * c;
    }
    return 0.0;
}

static Timing run(const std::vector<Vec3>& x0, const std::vector<double>& w0, double L, double skin, int threads,
                  int calls, bool virial, bool slabUpdate, unsigned seed) {
    std::vector<Vec3> x = x0;
    std::vector<double> w = w0;
    const int n = (int)x.size();
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 0.005 / std::sqrt(3.0));
    WeightedLJKernel k(SIGMA, EPS, 2.5 * SIGMA, skin, threads);
    std::vector<Vec3> f(n);
    double vir[9];
    const Vec3 box(L, L, L);
    auto t0 = std::chrono::steady_clock::now();
    k.compute(x, w, box, f, virial ? vir : nullptr);
    auto t1 = std::chrono::steady_clock::now();
    const long long r0 = k.getNumRebuilds();
    double total = 0;
    for (int c = 0; c < calls; ++c) {
        for (int i = 0; i < n; ++i) x[i] += Vec3(g(rng), g(rng), g(rng));  // not timed
        if (slabUpdate)
            for (int i = 0; i < n; ++i) w[i] = slabWeight(x[i][0], L);  // not timed
        std::fill(f.begin(), f.end(), Vec3());
        auto a = std::chrono::steady_clock::now();
        k.compute(x, w, box, f, virial ? vir : nullptr);
        auto b = std::chrono::steady_clock::now();
        total += std::chrono::duration<double, std::milli>(b - a).count();
    }
    Timing t;
    t.msPerCall = total / calls;
    t.msFirst = std::chrono::duration<double, std::milli>(t1 - t0).count();
    t.rebuilds = k.getNumRebuilds() - r0;
    t.pairs = k.getNumListPairs();
    t.active = k.getNumActive();
    return t;
}

static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IONBF, 0);
    int n = 32000, threads = 2, calls = 200, repeats = 5;
    std::vector<double> skins = {0.05, 0.1, 0.15};
    std::string configOut;
    int onlyCase = -1;
    for (int a = 1; a < argc; ++a) {
        std::string s = argv[a];
        auto next = [&]() -> std::string {
            if (a + 1 >= argc) throw std::invalid_argument("missing value for " + s);
            return argv[++a];
        };
        if (s == "--n")
            n = std::stoi(next());
        else if (s == "--threads")
            threads = std::stoi(next());
        else if (s == "--calls")
            calls = std::stoi(next());
        else if (s == "--repeats")
            repeats = std::stoi(next());
        else if (s == "--skin") {
            skins.clear();
            std::string v = next();
            size_t p = 0;
            while (p < v.size()) {
                size_t q = v.find(',', p);
                if (q == std::string::npos) q = v.size();
                skins.push_back(std::stod(v.substr(p, q - p)));
                p = q + 1;
            }
        } else if (s == "--case")
            onlyCase = std::stoi(next());
        else if (s == "--write-config")
            configOut = next();
        else {
            std::fprintf(stderr, "unknown argument %s\n", s.c_str());
            return 2;
        }
    }
    const double rho = 0.8 / (SIGMA * SIGMA * SIGMA);
    const double L = std::cbrt(n / rho);
    std::mt19937_64 rng(2024);
    std::vector<Vec3> x = randomConfig(n, L, 0.9 * SIGMA, rng);
    std::printf("N = %d, L = %.4f nm, rho* = 0.8, rc = 2.5 sigma = %.3f nm, threads = %d, pair loop %s\n", n, L,
                2.5 * SIGMA, threads, WeightedLJKernel::usesAVX2() ? "AVX2" : "SSE2");
    std::printf("moves: Gaussian, rms 0.005 nm per call; %d timed calls per run, median of %d runs\n\n", calls,
                repeats);

    if (!configOut.empty()) {
        std::vector<double> w(n, 1.0);
        std::vector<Vec3> f(n);
        WeightedLJKernel k(SIGMA, EPS, 2.5 * SIGMA, 0.1, threads);
        const double e = k.compute(x, w, Vec3(L, L, L), f, nullptr);
        FILE* fp = std::fopen(configOut.c_str(), "wb");
        if (!fp) {
            std::perror(configOut.c_str());
            return 1;
        }
        const int nn = n;
        std::fwrite(&nn, sizeof(int), 1, fp);
        std::fwrite(&L, sizeof(double), 1, fp);
        std::fwrite(&e, sizeof(double), 1, fp);
        std::fwrite(x.data(), sizeof(Vec3), n, fp);
        std::fwrite(f.data(), sizeof(Vec3), n, fp);
        std::fclose(fp);
        std::printf("wrote configuration and w = 1 forces to %s\n\n", configOut.c_str());
    }

    struct Case {
        const char* name;
        std::vector<double> w;
        bool virial;
        bool slabUpdate = false;
    };
    std::vector<Case> cases;
    cases.push_back({"w = 1 (all active)", std::vector<double>(n, 1.0), false});
    cases.push_back({"w = 1, with virial", std::vector<double>(n, 1.0), true});
    {
        std::vector<double> w(n, 0.0);
        std::mt19937_64 r2(7);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        for (int i = 0; i < n; ++i) w[i] = u(r2) < 0.25 ? 1.0 : 0.0;
        cases.push_back({"25% active (random particles)", w, false});
    }
    {
        std::vector<double> w(n, 0.0);
        for (int i = 0; i < n; ++i) w[i] = x[i][0] < 0.25 * L ? 1.0 : 0.0;
        cases.push_back({"25% active (slab x < L/4)", w, false});
    }
    {
        std::vector<double> w(n, 0.0);
        for (int i = 0; i < n; ++i) w[i] = slabWeight(x[i][0], L);
        cases.push_back({"slab w(x): 1/8 atomistic + 2x1/16 hybrid", w, false});
        cases.push_back({"slab w(x) recomputed every call (crossing)", w, false, true});
        cases.push_back({"  the same, with virial", w, true, true});
    }

    for (size_t ci = 0; ci < cases.size(); ++ci) {
        const Case& c = cases[ci];
        if (onlyCase >= 0 && (size_t)onlyCase != ci) continue;
        for (double skin : skins) {
            std::vector<double> ms, first;
            Timing last{};
            long long reb = 0;
            for (int r = 0; r < repeats; ++r) {
                Timing t = run(x, c.w, L, skin, threads, calls, c.virial, c.slabUpdate, 100 + r);
                ms.push_back(t.msPerCall);
                first.push_back(t.msFirst);
                reb += t.rebuilds;
                last = t;
            }
            std::printf("%-42s skin %.3f nm: %7.3f ms/call (min %.3f)  [active %5d, list pairs %8lld, "
                        "rebuilds %.1f per %d calls, first call %.2f ms]\n",
                        c.name, skin, median(ms), *std::min_element(ms.begin(), ms.end()), last.active, last.pairs,
                        (double)reb / repeats, calls, median(first));
        }
    }
    return 0;
}
