#ifndef OPENMM_MPC_COLLISION_FORCE_IMPL_H_
#define OPENMM_MPC_COLLISION_FORCE_IMPL_H_

#include "MPCCollisionForce.h"
#include "MPCKernels.h"
#include "internal/CollisionParams.h"
#include "openmm/Kernel.h"
#include "openmm/internal/ForceImpl.h"
#include <map>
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
private:
    void copyParameters();
    const MPCCollisionForce& owner;
    CollisionParams params, passParams; ///< the collision's, and the thermostat pass's (thermostatOnly set when there are passes)
    OpenMM::Kernel kernel;
    bool hostFallback = false; ///< the platform has no ApplyMPCCollisionKernel: the host collider runs
    std::string platformName;
    int numParticles = 0;
    CollisionStats lastStats;
    long long lastCollisionIndex = -1;
};

} // namespace OpenMMMPC

#endif
