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
    /** Whether its thermostat passes can run on a subset of the particles (there are passes, w from a region). */
    bool passesOnSubset() const { return passParams.thermostatOnly && params.useGeometry; }
    /** The region whose w(r_cm) gives each cell's P = 1 - w. */
    const RegionGeometry& collisionRegion() const { return params.geometry; }
    /**
     * The thermostat pass of MD step ``step`` on n particles only (flat arrays as MPCCollider takes them,
     * in ascending index order), velocities updated in place. A pass touches only the cells with
     * w(r_cm) > 0, so this equals the pass over all particles bit for bit when the subset holds
     * every particle that lies within one cell extent (a along x for a slab, a sqrt(3) for a sphere)
     * of the region's outer edge: a cell with any other particle has its centre of mass outside.
     */
    void thermostatPassOnSubset(OpenMM::ContextImpl& context, long long step, int n, const double* positions,
                                double* velocities, const double* masses);
private:
    void copyParameters();
    const MPCCollisionForce& owner;
    CollisionParams params, passParams; ///< the collision's, and the thermostat pass's (thermostatOnly set when there are passes)
    MPCCollider collider;
    std::vector<double> masses, weights;
    std::vector<OpenMM::Vec3> positions, velocities;
    std::unique_ptr<Workers> pool; ///< none with one thread
    CollisionStats lastStats;
    long long lastCollisionIndex = -1;
};

} // namespace OpenMMMPC

#endif
