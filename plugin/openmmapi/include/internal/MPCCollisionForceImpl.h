#ifndef OPENMM_MPC_COLLISION_FORCE_IMPL_H_
#define OPENMM_MPC_COLLISION_FORCE_IMPL_H_

#include "MPCCollisionForce.h"
#include "MPCCollider.h"
#include "internal/CollisionParams.h"
#include "openmm/internal/CustomCPPForceImpl.h"
#include "Parallel.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {

/** Collides the Context's velocities in updateContextState; adds no force and no energy. */
class MPCCollisionForceImpl : public OpenMM::CustomCPPForceImpl {
public:
    explicit MPCCollisionForceImpl(const MPCCollisionForce& owner) : CustomCPPForceImpl(owner), owner(owner) {}
    const MPCCollisionForce& getOwner() const { return owner; }
    void initialize(OpenMM::ContextImpl& context);
    double computeForce(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& positions,
                        std::vector<OpenMM::Vec3>& forces) { return 0.0; }
    /** No force, no energy: skips the base class's per-step copy of a zero force array. */
    double calcForcesAndEnergy(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
        return 0.0;
    }
    void updateContextState(OpenMM::ContextImpl& context, bool& forcesInvalid);
    void updateParametersInContext(OpenMM::ContextImpl& context) { copyParameters(); }
    std::vector<long long> getLastStats() const;
private:
    void copyParameters();
    CollisionStats collideColliding(const CollisionParams& params, const double box[3], long long index);
    const MPCCollisionForce& owner;
    CollisionParams params, passParams; ///< the collision's, and the thermostat pass's (thermostatOnly set when there are passes)
    MPCCollider collider;
    std::vector<double> masses, weights;
    std::vector<OpenMM::Vec3> positions, velocities;
    // The particles that collide (all but MPCCollisionForce::setNonCollidingParticles), and their
    // positions, velocities, masses and w gathered where some do not.
    std::vector<int> colliding;
    std::vector<double> collidingMasses, collidingWeights;
    std::vector<OpenMM::Vec3> collidingPositions, collidingVelocities;
    std::unique_ptr<Workers> pool; ///< none with one thread
    CollisionStats lastStats;
    long long lastCollisionIndex = -1;
};

} // namespace OpenMMMPC

#endif
