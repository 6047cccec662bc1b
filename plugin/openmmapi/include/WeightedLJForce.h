#ifndef OPENMM_MPC_WEIGHTED_LJ_FORCE_H_
#define OPENMM_MPC_WEIGHTED_LJ_FORCE_H_

#include "WeightSource.h"
#include "openmm/Context.h"
#include "openmm/Force.h"
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * Weighted Lennard-Jones: f_ij = w_i w_j f_ij^LJ (no grad-w term), energy sum w_i w_j (U(r) - U(rc)),
 * periodic minimum image, cutoff rc, own neighbour list with a skin. Particles with w = 0 do no work.
 */
class WeightedLJForce : public OpenMM::Force, public WeightSource {
public:
    WeightedLJForce(double sigma, double epsilon, double cutoff, double skin);
    double getSigma() const { return sigma; }
    double getEpsilon() const { return epsilon; }
    double getCutoff() const { return cutoff; }
    double getSkin() const { return skin; }
    /** Capped core below this distance, nm (0, the default: none); in [0, cutoff). */
    void setCapDistance(double capDistance);
    double getCapDistance() const { return capDistance; }
    /** Threads; 0 (default): the CPU platform's Threads, else all cores. */
    void setNumThreads(int numThreads);
    int getNumThreads() const { return numThreads; }
    void updateParametersInContext(OpenMM::Context& context);
    /** Which kernel computes the force in the Context (a device kernel, or host code), for the run's log. */
    std::string getKernelName(OpenMM::Context& context) const;
    /** The pair virial sum_{i<j} r_ij (x) F_ij of the last evaluation in the Context, 9 values row-major (kJ/mol). */
    std::vector<double> getLastVirial(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
    /**
     * Solute particles: always atomistic (w = 1), each with its own sigma (nm) and epsilon (kJ/mol).
     * A solute particle interacts with every other (solvent) particle j by Lorentz-Berthelot mixing,
     * weighted by w_j, with the capped core scaled to the pair (capDistance sigma_ij / sigma); not with
     * other solute particles (the solute's own forces hold those). Its w from the region or the
     * per-particle weights is ignored. Replaces any earlier set; empty vectors remove the solute.
     */
    void setSoluteParticles(const std::vector<int>& indices, const std::vector<double>& sigmas,
                            const std::vector<double>& epsilons);
    const std::vector<int>& getSoluteIndices() const { return soluteIndices; }
    const std::vector<double>& getSoluteSigmas() const { return soluteSigmas; }
    const std::vector<double>& getSoluteEpsilons() const { return soluteEpsilons; }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    double sigma, epsilon, cutoff, skin;
    double capDistance = 0.0;
    int numThreads = 0;
    std::vector<int> soluteIndices;
    std::vector<double> soluteSigmas, soluteEpsilons;
};

} // namespace OpenMMMPC

#endif
