#ifndef OPENMM_MPC_REFERENCE_STREAMING_STEP_KERNEL_H_
#define OPENMM_MPC_REFERENCE_STREAMING_STEP_KERNEL_H_

// MPCStreamingIntegrator's kernel on the Reference and CPU platforms, which both keep positions,
// velocities and forces in ReferencePlatform::PlatformData.

#include "internal/RegionWeight.h"
#include "internal/StreamingStepKernel.h"
#include "internal/SubsetForceImpl.h"
#include "Parallel.h"
#include "openmm/Context.h"
#include "openmm/VerletIntegrator.h"
#include "openmm/reference/ReferencePlatform.h"
#include <memory>
#include <vector>

namespace OpenMMMPC {

class MPCCollisionForceImpl;

class ReferenceStreamingStepKernel : public IntegrateMPCStreamingStepKernel {
public:
    ReferenceStreamingStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data)
        : IntegrateMPCStreamingStepKernel(name, platform), data(data) {}
    void initialize(const OpenMM::System& system, const MPCStreamingIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator, int steps);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);
    StreamingDiagnostics diagnostics() const { return stats; }
    void createCheckpoint(std::ostream& stream) const;
    void loadCheckpoint(std::istream& stream);
private:
    /** What the Context's forces allow, read at the start of every step() call (a region may have changed). */
    /** The sets' rules from the System's forces; foreignOnSolute: forces other than the plugin's act on the solute only. */
    void makePlan(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);
    /** The foreign forces through the Context (the plugin forces suspended) into *data.forces. */
    void foreignForcesThroughContext(OpenMM::ContextImpl& context);
    /** The foreign forces in the solute System's private Context, at the Context's positions and box: in
     *  soluteForces, one per solute System particle. */
    void foreignForcesOnSolute(OpenMM::ContextImpl& context);
    /** Makes the private Context of the integrator's solute System where it has one and the foreign forces
     *  act on the solute alone; checks it once against the Context's forces. */
    void prepareSoluteContext(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);
    /** A step at which every particle must be current: a collision, or a thermostat pass that cannot run
     *  on the active particles alone. */
    bool isSyncStep(long long step) const;
    bool isCollisionStep(long long step) const;
    bool isPassStep(long long step) const;
    /** The thermostat passes of ``step`` on the active particles (which hold every particle a pass can
     *  touch). True if a drifting particle's new velocity may now take it to a force: select again. */
    bool passOnActive(OpenMM::ContextImpl& context, long long step, double dt, double margin, const double box[3]);
    /** The end of a selection made at ``step``: the next sync step; without collisions, the end of the call. */
    long long horizonEnd(long long step, long long callEnd) const;
    /** Brings every particle to the current step for the caller, keeping the flights' anchors aside. */
    void leaveCurrent(double dt, const double box[3]);
    /** Whether the Context holds exactly what leaveCurrent wrote (and the region and box are the same): then
     *  the anchors are put back and the sets kept. */
    bool continues(const double box[3]);
    /** Splits the particles into active and inactive for the steps [step, horizonEnd). */
    void selectActive(long long step, long long horizonEnd, double dt, double margin, const double box[3]);
    /** Moves the particles from step ``anchor`` to ``toStep`` in straight lines (anchor becomes toStep). */
    void stream(const std::vector<int>& particles, long long& anchor, long long toStep, double dt);
    /** Brings the inactive and the drifting particles to ``toStep``. */
    void streamInactive(long long toStep, double dt);
    /** Whether particle i (current) can reach a force before the end of the selection's horizon. */
    bool mayFeelForce(int i, long long step, double dt, double margin, const double box[3]) const;
    /** Inactive particles (at their streamed positions) where a force can act: should be none. */
    long long countViolations(long long step, double dt, const double box[3]) const;
    void removeMomentum();
    /** The plugin forces on the active particles, summed in the Context's order (as OpenMM sums them). */
    void computeActiveForces(OpenMM::ContextImpl& context);
    /** VerletIntegrator's update of the active particles with activeForces. */
    void leapfrogActive(double dt);
    void fallbackStep(OpenMM::ContextImpl& context, const MPCStreamingIntegrator& integrator);

    OpenMM::ReferencePlatform::PlatformData& data;
    std::vector<double> masses, inverseMasses;
    bool streaming = false;
    std::vector<SubsetForceImpl*> subsetForces;
    /// The plugin forces' solute (always forced) and its flag per particle; whether the System's other
    /// forces (restricted to the solute) are evaluated through the Context at every step, in these groups.
    std::vector<int> solute;
    std::vector<char> isSolute, nonColliding; ///< nonColliding: a collision force's non-colliding particles
    std::vector<int> passMembers;             ///< the active particles a thermostat pass sees
    bool evaluateForeign = false;
    int groupsForForeign = 0;
    /// The solute System's private Context (see MPCStreamingIntegrator::setSoluteSystem); useSoluteContext:
    /// it evaluates the foreign forces; soluteContextRefused: its check failed for this System.
    std::shared_ptr<const OpenMM::System> soluteSystem;
    std::unique_ptr<OpenMM::VerletIntegrator> soluteIntegrator;
    std::unique_ptr<OpenMM::Context> soluteContext;
    std::vector<int> soluteSystemParticles; ///< the Context's particle of each solute System particle
    std::vector<OpenMM::Vec3> solutePositions, soluteForces;
    bool useSoluteContext = false, soluteContextRefused = false;
    std::vector<RegionGeometry> regions; ///< where the forces act
    /** A region a particle must stay clear of beyond its reach: where forces act (``force``), and/or by
     *  ``passExtra`` nm more where a thermostat pass may touch its cell (negative: no pass). */
    struct Clearance {
        RegionGeometry region;
        bool force;
        double passExtra;
    };
    /** Adds a requirement, merged with one on the same region (the forces usually share one). */
    void addClearance(const RegionGeometry& region, bool force, double passExtra);
    std::vector<Clearance> clearances;
    std::vector<MPCCollisionForceImpl*> collisions;
    bool passesOnActive = false; ///< the thermostat passes run on the active particles, not at sync steps
    std::vector<double> activeMasses;
    std::vector<OpenMM::Vec3> activeVelocities;
    /// active = forced + drifting in index order (the passes' subset); forced: integrated, the force
    /// subset; drifting: feel no force, streamed and brought current at every pass; inactive: streamed.
    std::vector<int> active, forced, drifting, inactive, previousForced;
    std::vector<OpenMM::Vec3> activePositions, activeForces, forceScratch;
    /// The host threads for the per-particle loops over the active set (none for one), and per thread
    /// whether a pass made a particle that may now reach a force.
    std::shared_ptr<Workers> team;
    std::vector<char> threadReselect;
    bool subsetChanged = true;
    long long anchorStep = 0;      ///< the step at which the inactive particles' positions are current
    long long driftAnchorStep = 0; ///< the same for the drifting particles
    long long selectionEnd = 0;    ///< the end of the last selection's horizon
    StreamingDiagnostics stats;
    // What the last call left in the Context, to continue from it (see continues()).
    bool hasContinuation = false;
    long long writtenStep = 0;
    double writtenBox[3] = {0.0, 0.0, 0.0};
    std::vector<OpenMM::Vec3> writtenPositions, writtenVelocities, savedInactive, savedDrifting;
    std::vector<Clearance> writtenClearances;
};

} // namespace OpenMMMPC

#endif
