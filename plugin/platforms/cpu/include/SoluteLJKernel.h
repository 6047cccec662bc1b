#ifndef OPENMM_MPC_SOLUTE_LJ_KERNEL_H_
#define OPENMM_MPC_SOLUTE_LJ_KERNEL_H_

/*
 * Solute-solvent Lennard-Jones pairs of WeightedLJForce.
 *
 * A solute particle i is always atomistic (w_i = 1) and carries its own sigma_i, epsilon_i; a solvent
 * particle j carries the solvent's sigma_s, epsilon_s and its current w_j. Their pair uses
 * Lorentz-Berthelot mixing, sigma_ij = (sigma_i + sigma_s)/2, epsilon_ij = sqrt(epsilon_i epsilon_s):
 *
 *   f_ij = w_j f_ij^LJ,   U = sum_{i solute, j solvent, r < rc} w_j (U_ij(r) - U_ij(rc)),
 *
 * with the capped core of the solvent (the force held at |F_ij(rcap_ij)| below rcap_ij), scaled with
 * the pair: rcap_ij = capRatio sigma_ij, capRatio = capDistance / sigma_s. Solute pairs among
 * themselves are not computed (the solute's own forces hold them); solvent with w = 0 costs nothing.
 *
 * At every call the active solvent (w > 0) in the cells around the solute particles is binned into
 * cells of edge >= rc and each solute particle visits the cells around it: an O(N) cell pass on the
 * team's threads, a counting sort, and O(N_solute x neighbours) pairs on the caller's thread (a
 * solute is small next to the solvent). Minimum image from the caller's coordinates, double
 * precision, the same arithmetic as a brute-force loop.
 */

#include "Parallel.h"
#include "openmm/Vec3.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {

class SoluteLJKernel {
public:
    /** Solvent sigma (nm), epsilon (kJ/mol), the cutoff (nm), the solvent's cap distance (nm, 0: none) and
     *  the threads of the cell pass (Parallel.h's shared team). */
    SoluteLJKernel(double sigma, double epsilon, double cutoff, double capDistance, int numThreads = 1);
    /** The solute: particle indices with their own sigma (nm) and epsilon (kJ/mol). */
    void setSolute(const std::vector<int>& indices, const std::vector<double>& sigmas,
                   const std::vector<double>& epsilons);
    int getNumSolute() const { return (int) index.size(); }
    const std::vector<int>& getIndices() const { return index; }
    /**
     * Adds the solute-solvent forces to ``forces`` and their virial (9 values, row-major) to ``virial``
     * (if not null); returns their energy. ``weights``: the solvent's w, one per particle (the solute's
     * entries are ignored); ``isSolute``: one flag per particle.
     */
    double compute(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& weights,
                   const std::vector<char>& isSolute, const double box[3], std::vector<OpenMM::Vec3>& forces,
                   double* virial);
private:
    struct Pair {
        double sig2, c48, c24, c4, shift, rcap, rcap2, fcap;
    };
    double sigma, epsilon, cutoff, capRatio;
    std::vector<int> index;
    std::vector<Pair> pair;            // mixed parameters of solute particle k with the solvent
    std::vector<int> cellStart, cellParticles, cellIndex, fill;  // scratch: the binned active solvent
    std::vector<char> visited;                                    // scratch: the cells a solute particle visits
    std::shared_ptr<Workers> team;
};

} // namespace OpenMMMPC

#endif
