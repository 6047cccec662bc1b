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

#include "WeightedLJKernelImpl.h"
#include "LJPairLoop.h"
#include "Parallel.h"
#include <stdexcept>
#include <string>
#include <thread>

namespace OpenMMMPC {

using namespace lj;

WeightedLJKernel::Impl::Impl(double sigma_, double epsilon_, double cutoff_, double skin_, int nt)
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

void WeightedLJKernel::Impl::setThreads(int nt) {
    if (nt <= 0) nt = std::max(1u, std::thread::hardware_concurrency());
    if (nt == numThreads) return;
    pool = makeWorkers(nt);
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


// One pair, the same arithmetic as a lane of the SIMD loop. Adds the force on a to fa, on b to fb.
void WeightedLJKernel::Impl::pairScalar(const double* a, const double* b, double* fa, double* fbj, double* out,
                                        bool vir) const {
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
void WeightedLJKernel::Impl::computeExtras(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights, double* fb,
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
double WeightedLJKernel::Impl::compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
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
    runThreads(phaseA);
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
    auto phaseB = [&](int t) {
        double* fb = fbuf[t].data();
        const int b = part[t];
        const int e = (t == 0) ? nslots : Na + 1;
        std::memset(fb + 4 * (size_t)b, 0, 4 * sizeof(double) * (size_t)(e - b));
        double* out = acc[t].out;
        for (int q = 0; q < 7; ++q) out[q] = 0.0;
        pairLoop(pa, b, part[t + 1], fb, out, vir);
    };
    runThreads(phaseB);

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
    runThreads(phaseC);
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

void WeightedLJKernel::forEachRange(int count, const std::function<void(int, int)>& body) {
    parallelRanges(impl->pool.get(), count, body);
}

void WeightedLJKernel::setNumThreads(int numThreads) { impl->setThreads(numThreads); impl->valid = false; }
int WeightedLJKernel::getNumThreads() const { return impl->numThreads; }
long long WeightedLJKernel::getNumRebuilds() const { return impl->rebuilds; }
int WeightedLJKernel::getNumActive() const { return impl->Na - impl->numLeavers + impl->numExtra; }
int WeightedLJKernel::getNumUnlisted() const { return impl->numExtra; }
long long WeightedLJKernel::getNumListPairs() const { return impl->listPairs; }
int WeightedLJKernel::getCellMode() const { return impl->cellMode; }
void WeightedLJKernel::forceRebuild() { impl->valid = false; }
bool WeightedLJKernel::usesAVX2() { return lj::haveAVX2(); }

} // namespace OpenMMMPC
