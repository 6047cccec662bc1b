// Interleaved timing of WeightedLJKernel (w = 1 and a 25% slab) against OpenMM's NonbondedForce on the
// CPU platform in the same process: blocks of kernel calls and blocks of OpenMM MD steps alternate,
// so that machine load drifts affect both alike; reports medians and the median of per-round ratios.
//
//   bench_vs_openmm [--n 32000] [--threads 2] [--rounds 7] [--calls 40] [--skin 0.1]
#include "OpenMM.h"
#include "WeightedLJKernel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

using OpenMM::Vec3;
using OpenMMMPC::WeightedLJKernel;

static const double SIGMA = 0.34, EPS = 0.99774, MASS = 39.948;

static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

static double nowMs() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IONBF, 0);
    int n = 32000, threads = 2, rounds = 7, calls = 40;
    double skin = 0.1;
    for (int a = 1; a + 1 < argc; a += 2) {
        std::string s = argv[a];
        if (s == "--n") n = std::stoi(argv[a + 1]);
        else if (s == "--threads") threads = std::stoi(argv[a + 1]);
        else if (s == "--rounds") rounds = std::stoi(argv[a + 1]);
        else if (s == "--calls") calls = std::stoi(argv[a + 1]);
        else if (s == "--skin") skin = std::stod(argv[a + 1]);
    }
    const double L = std::cbrt(n / (0.8 / (SIGMA * SIGMA * SIGMA)));
    const double rc = 2.5 * SIGMA;
    // start: jittered simple cubic lattice, then relaxed and equilibrated with NonbondedForce
    std::mt19937_64 rng(3);
    std::vector<Vec3> x;
    {
        const int m = (int)std::ceil(std::cbrt((double)n));
        const double a = L / m;
        std::vector<Vec3> sites;
        for (int i = 0; i < m; ++i)
            for (int j = 0; j < m; ++j)
                for (int k = 0; k < m; ++k) sites.push_back(Vec3((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a));
        std::shuffle(sites.begin(), sites.end(), rng);
        x.assign(sites.begin(), sites.begin() + n);
    }
    {
        const char* dir = std::getenv("OPENMM_PLUGIN_DIR");
#ifdef WLJ_OPENMM_PLUGIN_DIR
        if (dir == nullptr) dir = WLJ_OPENMM_PLUGIN_DIR;
#endif
        OpenMM::Platform::loadPluginsFromDirectory(dir ? std::string(dir) : OpenMM::Platform::getDefaultPluginsDirectory());
    }
    OpenMM::System system;
    system.setDefaultPeriodicBoxVectors(Vec3(L, 0, 0), Vec3(0, L, 0), Vec3(0, 0, L));
    auto* nb = new OpenMM::NonbondedForce();
    nb->setNonbondedMethod(OpenMM::NonbondedForce::CutoffPeriodic);
    nb->setCutoffDistance(rc);
    nb->setUseDispersionCorrection(false);
    nb->setUseSwitchingFunction(false);
    for (int i = 0; i < n; ++i) {
        system.addParticle(MASS);
        nb->addParticle(0.0, SIGMA, EPS);
    }
    system.addForce(nb);
    OpenMM::VerletIntegrator integ(0.005);
    OpenMM::Platform& cpu = OpenMM::Platform::getPlatformByName("CPU");
    std::map<std::string, std::string> props = {{"Threads", std::to_string(threads)}};
    OpenMM::Context ctx(system, integ, cpu, props);
    ctx.setPositions(x);
    OpenMM::LocalEnergyMinimizer::minimize(ctx, 10.0, 100);
    ctx.setVelocitiesToTemperature(150.0, 7);
    integ.step(200);
    x = ctx.getState(OpenMM::State::Positions).getPositions();
    std::printf("N = %d, L = %.4f nm, rc = %.3f nm, skin %.3f nm, threads %d, OpenMM %s CPU platform, pair loop %s\n",
                n, L, rc, skin, threads, OpenMM::Platform::getOpenMMVersion().c_str(),
                WeightedLJKernel::usesAVX2() ? "AVX2" : "SSE2");
    std::printf("per round: %d kernel calls (w = 1), %d kernel calls (25%% slab w(x) recomputed per call), %d OpenMM "
                "MD steps (Verlet, 5 fs); kernel moves: Gaussian rms 0.005 nm per call\n\n",
                calls, calls, calls);

    // slab weights, ~25% w > 0
    auto slabW = [&](double xx) {
        const double xc = 0.5 * L, dat = L / 8, dhy = L / 16;
        double d = xx - xc;
        d -= L * std::round(d / L);
        const double s = std::fabs(d);
        if (s < dat / 2) return 1.0;
        if (s < dat / 2 + dhy) {
            const double c = std::cos(M_PI * (s - dat / 2) / (2 * dhy));
            return c * c;
        }
        return 0.0;
    };
    WeightedLJKernel k1(SIGMA, EPS, rc, skin, threads), k2(SIGMA, EPS, rc, skin, threads);
    std::vector<Vec3> x1 = x, x2 = x, f(n);
    std::vector<double> w1(n, 1.0), w2(n);
    std::normal_distribution<double> g(0.0, 0.005 / std::sqrt(3.0));
    std::vector<double> t1, t2, tomm, r1, r2;
    double vir[9];
    long long reb1 = 0, reb2 = 0;
    for (int r = 0; r < rounds + 1; ++r) {
        double s1 = 0, s2 = 0;
        const long long b1 = k1.getNumRebuilds(), b2 = k2.getNumRebuilds();
        for (int c = 0; c < calls; ++c) {
            for (int i = 0; i < n; ++i) x1[i] += Vec3(g(rng), g(rng), g(rng));
            std::fill(f.begin(), f.end(), Vec3());
            const double a = nowMs();
            k1.compute(x1, w1, Vec3(L, L, L), f, vir);
            s1 += nowMs() - a;
        }
        for (int c = 0; c < calls; ++c) {
            for (int i = 0; i < n; ++i) x2[i] += Vec3(g(rng), g(rng), g(rng));
            for (int i = 0; i < n; ++i) w2[i] = slabW(x2[i][0]);
            std::fill(f.begin(), f.end(), Vec3());
            const double a = nowMs();
            k2.compute(x2, w2, Vec3(L, L, L), f, vir);
            s2 += nowMs() - a;
        }
        const double a = nowMs();
        integ.step(calls);
        ctx.getState(OpenMM::State::Energy);
        const double so = nowMs() - a;
        if (r == 0) continue;  // warm-up round
        reb1 += k1.getNumRebuilds() - b1;
        reb2 += k2.getNumRebuilds() - b2;
        t1.push_back(s1 / calls);
        t2.push_back(s2 / calls);
        tomm.push_back(so / calls);
        r1.push_back(s1 / so);
        r2.push_back(s2 / so);
        std::printf("round %d: kernel w=1 %.3f ms/call, kernel slab %.3f ms/call, NonbondedForce %.3f ms/step\n", r,
                    s1 / calls, s2 / calls, so / calls);
    }
    std::printf("\nmedian over %d rounds (virial requested in the kernel calls):\n", rounds);
    std::printf("  kernel, w = 1:              %7.3f ms/call  (rebuilds: %.1f per 100 calls)\n", median(t1),
                100.0 * reb1 / (rounds * (double)calls));
    std::printf("  kernel, 25%% slab, crossing: %7.3f ms/call  (rebuilds: %.1f per 100 calls)\n", median(t2),
                100.0 * reb2 / (rounds * (double)calls));
    std::printf("  NonbondedForce MD step:     %7.3f ms/step\n", median(tomm));
    std::printf("  ratio kernel(w=1) / NonbondedForce: %.2f (median of per-round ratios)\n", median(r1));
    std::printf("  ratio kernel(slab) / NonbondedForce: %.2f\n", median(r2));
    return 0;
}
