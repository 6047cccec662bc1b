#ifndef OPENMM_MPC_COLLISION_FORCE_IMPL_H_
#define OPENMM_MPC_COLLISION_FORCE_IMPL_H_

#include "MPCCollider.h"
#include "MPCCollisionForce.h"
#include "MPCKernels.h"
#include "Parallel.h"
#include "internal/CollisionParams.h"
#include "openmm/Kernel.h"
#include "openmm/internal/ForceImpl.h"
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace OpenMMMPC {

/**
 * Collides the Context's velocities in updateContextState with the platform's
 * ApplyMPCCollisionKernel; adds no force and no energy. A platform without that kernel (no
 * device library loaded for it) gets the host collider through ContextImpl instead, so the force
 * runs everywhere; describe() says which one ran.
 */
class MPCCollisionForceImpl : public OpenMM::ForceImpl {
public:
    explicit MPCCollisionForceImpl(const MPCCollisionForce& owner) : owner(owner) {}
    const MPCCollisionForce& getOwner() const { return owner; }
    void initialize(OpenMM::ContextImpl& context);
    double calcForcesAndEnergy(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
        return 0.0;
    }
    void updateContextState(OpenMM::ContextImpl& context, bool& forcesInvalid);
    std::map<std::string, double> getDefaultParameters() { return {}; }
    /** None required: every platform can run the host collider (see the class comment). */
    std::vector<std::string> getKernelNames() { return {}; }
    void updateParametersInContext(OpenMM::ContextImpl& context);
    std::vector<long long> getLastStats() const;
    /** Which kernel collides in this Context (for the run's log). */
    std::string describeKernel() const;
    /** Whether its thermostat passes can run on a subset of the particles (there are passes, w from a
     *  region); the subset must leave out the non-colliding particles, as the full pass does. */
    bool passesOnSubset() const {
        return passParams.thermostatOnly && params.useGeometry;
    }
    /** The region whose w(r_cm) gives each cell's P = 1 - w. */
    const RegionGeometry& collisionRegion() const { return params.geometry; }
    /**
     * The thermostat pass of MD step ``step`` on n particles only (flat arrays as MPCCollider takes them,
     * in ascending index order), velocities updated in place. A pass touches only the cells with
     * w(r_cm) > 0, so this equals the pass over all particles bit for bit when the subset holds
     * every particle that lies within one cell extent (a along x for a slab, a sqrt(3) for a sphere)
     * of the region's outer edge: a cell with any other particle has its centre of mass outside.
     * Host only (the streaming integrator runs on Reference and CPU): its own MPCCollider, made at the first call.
     */
    void thermostatPassOnSubset(OpenMM::ContextImpl& context, long long step, int n, const double* positions,
                                double* velocities, const double* masses);
private:
    void copyParameters();
    const MPCCollisionForce& owner;
    CollisionParams params, passParams; ///< the collision's, and the thermostat pass's (thermostatOnly set when there are passes)
    OpenMM::Kernel kernel;
    bool hostFallback = false; ///< the platform has no ApplyMPCCollisionKernel: the host collider runs
    std::string platformName;
    int numParticles = 0, numThreads = 1;
    CollisionStats lastStats;
    long long lastCollisionIndex = -1;
    // The thermostat passes on a subset (thermostatPassOnSubset): a host collider of their own.
    std::unique_ptr<MPCCollider> subsetCollider;
    std::shared_ptr<Workers> subsetPool; ///< none with one thread
};

} // namespace OpenMMMPC

#endif
