#ifndef OPENMM_MPC_WEIGHTED_LJ_FORCE_H_
#define OPENMM_MPC_WEIGHTED_LJ_FORCE_H_

#include "WeightSource.h"
#include "openmm/Context.h"
#include "openmm/Force.h"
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
    /** The pair virial sum_{i<j} r_ij (x) F_ij of the last evaluation in the Context, 9 values row-major (kJ/mol). */
    std::vector<double> getLastVirial(OpenMM::Context& context) const;
    bool usesPeriodicBoundaryConditions() const { return true; }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    double sigma, epsilon, cutoff, skin;
    double capDistance = 0.0;
    int numThreads = 0;
};

} // namespace OpenMMMPC

#endif
