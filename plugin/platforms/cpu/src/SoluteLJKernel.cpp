// Solute-solvent pairs of WeightedLJForce: see SoluteLJKernel.h.

#include "SoluteLJKernel.h"
#include "internal/RegionWeight.h"
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace OpenMMMPC {

SoluteLJKernel::SoluteLJKernel(double sigma, double epsilon, double cutoff, double capDistance, int numThreads)
    : sigma(sigma), epsilon(epsilon), cutoff(cutoff), capRatio(capDistance / sigma), team(makeWorkers(numThreads)) {}

void SoluteLJKernel::setSolute(const std::vector<int>& indices, const std::vector<double>& sigmas,
                               const std::vector<double>& epsilons) {
    if (sigmas.size() != indices.size() || epsilons.size() != indices.size())
        throw std::invalid_argument("SoluteLJKernel: one sigma and one epsilon per solute particle");
    index = indices;
    pair.resize(indices.size());
    const double rc2 = cutoff * cutoff;
    for (size_t k = 0; k < indices.size(); k++) {
        Pair& p = pair[k];
        const double s = 0.5 * (sigmas[k] + sigma), e = std::sqrt(epsilons[k] * epsilon);
        p.sig2 = s * s;
        p.c48 = 48.0 * e;
        p.c24 = 24.0 * e;
        p.c4 = 4.0 * e;
        const double s6c = std::pow(p.sig2 / rc2, 3);
        p.shift = p.c4 * (s6c * (s6c - 1.0));
        p.rcap = capRatio * s;
        p.rcap2 = p.rcap * p.rcap;
        if (p.rcap > 0.0) {
            const double s6 = std::pow(p.sig2 / p.rcap2, 3);
            p.fcap = p.c24 * (2.0 * s6 * s6 - s6) / p.rcap;  // |F_ij(rcap_ij)|
        } else {
            p.fcap = 0.0;
        }
    }
}

double SoluteLJKernel::compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                               const std::vector<char>& isSolute, const double box[3],
                               std::vector<OpenMM::Vec3>& forces, double* virial) {
    if (index.empty())
        return 0.0;
    const int n = (int) positions.size();
    // Cells of edge >= rc (a hair more, so that a rounded cell index never puts a pair within rc two
    // cells apart); with fewer than 3 along an edge every cell along it is visited once. Multiplications
    // by the inverses, not divisions: this binning is the kernel's O(N) part.
    int ncell[3];
    double inverseBox[3], cellsPerLength[3];
    for (int d = 0; d < 3; d++) {
        ncell[d] = std::max(1, (int) std::floor(box[d] / (cutoff * (1.0 + 1e-9))));
        inverseBox[d] = 1.0 / box[d];
        cellsPerLength[d] = ncell[d] / box[d];
    }
    const int numCells = ncell[0] * ncell[1] * ncell[2];
    auto cellOf = [&](const OpenMM::Vec3& r, int c[3]) {
        for (int d = 0; d < 3; d++) {
            const double x = r[d] - box[d] * std::floor(r[d] * inverseBox[d]);
            c[d] = std::min(ncell[d] - 1, std::max(0, (int) (x * cellsPerLength[d])));
        }
    };
    // The cells a solute particle visits (its own and the neighbours): only solvent there is binned.
    auto neighbourCells = [&](const OpenMM::Vec3& r, int offsets[3][3], int noff[3]) {
        int c[3];
        cellOf(r, c);
        for (int d = 0; d < 3; d++) {
            noff[d] = 0;
            if (ncell[d] >= 3)
                for (int o = -1; o <= 1; o++)
                    offsets[d][noff[d]++] = (c[d] + o + ncell[d]) % ncell[d];
            else
                for (int o = 0; o < ncell[d]; o++)
                    offsets[d][noff[d]++] = o;
        }
    };
    visited.assign(numCells, 0);
    for (int i : index) {
        int offsets[3][3], noff[3];
        neighbourCells(positions[i], offsets, noff);
        for (int a = 0; a < noff[2]; a++)
            for (int b = 0; b < noff[1]; b++)
                for (int e = 0; e < noff[0]; e++)
                    visited[(offsets[2][a] * ncell[1] + offsets[1][b]) * ncell[0] + offsets[0][e]] = 1;
    }
    // The cell of each active solvent particle in a visited cell, -1 for the rest (in parallel), then a
    // counting sort that keeps the input order within each cell.
    cellIndex.resize(n);
    parallelRanges(team.get(), n, [&](int begin, int end) {
        for (int j = begin; j < end; j++) {
            cellIndex[j] = -1;
            if (isSolute[j] || !(weights[j] > 0.0))
                continue;
            int c[3];
            cellOf(positions[j], c);
            const int cell = (c[2] * ncell[1] + c[1]) * ncell[0] + c[0];
            if (visited[cell])
                cellIndex[j] = cell;
        }
    });
    cellStart.assign(numCells + 1, 0);
    for (int j = 0; j < n; j++)
        if (cellIndex[j] >= 0)
            cellStart[cellIndex[j] + 1]++;
    for (int c = 0; c < numCells; c++)
        cellStart[c + 1] += cellStart[c];
    std::vector<int>& members = cellParticles;
    members.resize(cellStart[numCells]);
    fill.assign(cellStart.begin(), cellStart.end() - 1);
    for (int j = 0; j < n; j++)
        if (cellIndex[j] >= 0)
            members[fill[cellIndex[j]]++] = j;

    const double rc2 = cutoff * cutoff;
    double energy = 0.0, v[6] = {0, 0, 0, 0, 0, 0};
    for (size_t k = 0; k < index.size(); k++) {
        const int i = index[k];
        const Pair& p = pair[k];
        const OpenMM::Vec3& ri = positions[i];
        int offsets[3][3], noff[3];
        neighbourCells(ri, offsets, noff);
        double fi[3] = {0, 0, 0};
        for (int a = 0; a < noff[2]; a++)
            for (int b = 0; b < noff[1]; b++)
                for (int e = 0; e < noff[0]; e++) {
                    const int cell = (offsets[2][a] * ncell[1] + offsets[1][b]) * ncell[0] + offsets[0][e];
                    for (int m = cellStart[cell]; m < cellStart[cell + 1]; m++) {
                        const int j = members[m];
                        double d[3];
                        for (int q = 0; q < 3; q++) {
                            const double delta = ri[q] - positions[j][q];
                            d[q] = RegionGeometry::minimumImage(delta, box[q]);
                        }
                        double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if (!(r2 < rc2))
                            continue;
                        const double w = weights[j];
                        const bool capped = r2 < p.rcap2;
                        r2 = std::max(r2, 1e-40 * p.sig2);
                        const double inv = 1.0 / (capped ? p.rcap2 : r2);
                        const double s2 = p.sig2 * inv, s6 = s2 * s2 * s2;
                        double fs = w * (s6 * (p.c48 * s6 - p.c24)) * inv;
                        double u = w * (p.c4 * (s6 * (s6 - 1.0)) - p.shift);
                        if (capped) {  // the linear continuation below the cap: |F| held at fcap
                            const double r = std::sqrt(r2);
                            fs *= p.rcap / r;
                            u += w * (p.fcap * (p.rcap - r));
                        }
                        energy += u;
                        const double f[3] = {fs * d[0], fs * d[1], fs * d[2]};
                        for (int q = 0; q < 3; q++) {
                            fi[q] += f[q];
                            forces[j][q] -= f[q];
                        }
                        v[0] += f[0] * d[0];
                        v[1] += f[0] * d[1];
                        v[2] += f[0] * d[2];
                        v[3] += f[1] * d[1];
                        v[4] += f[1] * d[2];
                        v[5] += f[2] * d[2];
                    }
                }
        for (int q = 0; q < 3; q++)
            forces[i][q] += fi[q];
    }
    if (virial != nullptr) {
        const double full[9] = {v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]};
        for (int q = 0; q < 9; q++)
            virial[q] += full[q];
    }
    return energy;
}

} // namespace OpenMMMPC
