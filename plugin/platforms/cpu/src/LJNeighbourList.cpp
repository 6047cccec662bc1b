// The neighbour list of WeightedLJKernel: the active particles sorted by cell, and a Verlet half
// list (i < j, radius cutoff + skin) built in parallel over contiguous ranges of sorted particles.

#include "WeightedLJKernelImpl.h"
#include "Parallel.h"
#include <cstring>

namespace OpenMMMPC {

using namespace lj;

namespace {

// Appends to o the j in [jb, je) with |(a - r_j)|^2 < rl2 (branch-free, 4 candidates at a time);
// returns how many. o must have room for je - jb entries.
__attribute__((noinline)) size_t testRange(const double* __restrict X, const double* __restrict Y,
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

} // namespace

// cellMode 2: cells of edge >= rl/2, at least 5 per edge, 5x5x5 stencil pruned per particle;
// cellMode 1: cells of edge >= rl, at least 3 per edge, 27 cells with per-cell-pair shifts;
// cellMode 0: small box (some edge has < 3 cells of edge rl): distinct cells, minimum image.
void WeightedLJKernel::Impl::chooseCells() {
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

// Builds the sorted arrays, cell list and Verlet list from scratch.
void WeightedLJKernel::Impl::rebuild(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights) {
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
    runThreads(build);
    // 4. CSR
    nbStart.resize(Na + 1);
    nbStart[0] = 0;
    for (int k = 0; k < Na; ++k) nbStart[k + 1] = nbStart[k] + nbCount[k];
    nbList.resize(std::max<size_t>(nbStart[Na], 1));
    auto concat = [this](int t) {
        const int off = nbStart[buildPart[t]];
        if (tlUsed[t] > 0) std::memcpy(nbList.data() + off, tlList[t].data(), tlUsed[t] * sizeof(int));
    };
    runThreads(concat);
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

void WeightedLJKernel::Impl::buildRange(int t) {
    if (cellMode == 2)
        buildRangeSub(t);
    else if (cellMode == 1)
        buildRangeShift(t);
    else
        buildRangeSmall(t);
}

// Pads sorted particle i's list, out[before, used), to a multiple of 4 with the dummy slot Na (so that
// every SIMD group is full), counts its pairs; returns the end of the padded list.
size_t WeightedLJKernel::Impl::padList(std::vector<int>& out, size_t before, size_t used, int i, long long& pairs) {
    const size_t cnt = used - before;
    pairs += (long long)cnt;
    const size_t padded = (cnt + 3) & ~(size_t)3;
    if (out.size() < before + padded) out.resize(2 * (before + padded) + 64);
    for (size_t q = cnt; q < padded; ++q) out[before + q] = Na;
    nbCount[i] = (int)padded;
    return before + padded;
}

void WeightedLJKernel::Impl::buildRangeSub(int t) {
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
        used = padList(out, before, used, i, pairs);
    }
    tlUsed[t] = used;
    acc[t].out[7] = (double)pairs;
}

// Grid of at least 3 cells per edge: each of the 27 neighbour cells is a distinct cell with one
// periodic shift, so candidates are tested with wrapped coordinates and no minimum image.
void WeightedLJKernel::Impl::buildRangeShift(int t) {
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
        used = padList(out, before, used, i, pairs);
    }
    tlUsed[t] = used;
    acc[t].out[7] = (double)pairs;
}

// Fewer than 3 cells on some edge: distinct neighbour cells only, minimum image per candidate.
void WeightedLJKernel::Impl::buildRangeSmall(int t) {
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

} // namespace OpenMMMPC
