#ifndef OPENMM_MPC_STREAMING_INTEGRATOR_H_
#define OPENMM_MPC_STREAMING_INTEGRATOR_H_

// The MPC fluid at its own time step: leapfrog for the particles that can feel a force before the
// next collision, ballistic streaming once per collision interval for the rest.

#include "openmm/Integrator.h"
#include "openmm/Kernel.h"
#include "openmm/State.h"
#include "openmm/System.h"
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace OpenMMMPC {

struct StreamingDiagnostics;

/**
 * A leapfrog (VerletIntegrator) integrator that streams the MPC fluid between collisions.
 *
 * The region and the collision schedule are read from the System's plugin forces (one source of
 * truth): WeightedLJForce and BufferForce say where a force can act (w > 0, or inside the
 * hybrid layer), MPCCollisionForce when the velocities change (collision steps, the "sync steps", and
 * thermostat passes). At every sync step, and at a step() call whose state Python changed, the
 * particles are split into
 *   - forced: they may come within the acting region before the next sync step (clearance to it at
 *     most |v| times the time left plus reachMargin; |v_x| for a slab). They are integrated with
 *     exactly the arithmetic of OpenMM's VerletIntegrator, and the plugin forces are evaluated on
 *     them only;
 *   - drifting (only with thermostat passes): not forced, but within one cell extent more, so a pass
 *     may rescale them; streamed, brought current before every pass, which runs on the forced and
 *     drifting particles alone (it touches only cells with w(r_cm) > 0, which hold no others);
 *   - inactive: the rest. They feel no force until the next sync step (w = 0 and outside the
 *     buffer), so their straight-line flight is exact: they are moved by (steps · dt) · v at the next
 *     sync step and at the end of step(), so the collision, Python, reporters and checkpoints always
 *     see every particle current.
 * With every particle forced the result equals VerletIntegrator's. Where the Context still holds what
 * the last step() call left, the next call continues the flights from their anchors, so where step()
 * calls end does not change the trajectory; the anchors and sets go into Context checkpoints, so a
 * restart continues bit for bit. A state changed from Python starts a fresh selection.
 *
 * The streaming applies when every force in the System is an MPCCollisionForce or a
 * WeightedLJForce/BufferForce whose w follows from a region; otherwise (a foreign force, such as
 * CMMotionRemover, or per-particle weights) every particle is active and all forces are evaluated
 * by the Context, which is VerletIntegrator plus the momentum removal below.
 *
 * Momentum removal (off by default): the buffer force is an external field and does not conserve
 * momentum. With setMomentumRemoval(true) the total momentum is set to zero (v -= P/M for every
 * particle) at every collision step, after the collision; between collisions it drifts by the
 * buffer force's net impulse (see docs/theory.md). Constraints and virtual sites are not supported.
 */
class MPCStreamingIntegrator : public OpenMM::Integrator {
public:
    /** stepSize: the MD time step (ps), > 0. */
    explicit MPCStreamingIntegrator(double stepSize);
    /** Extra clearance (nm, >= 0; default 0.01) a particle must keep beyond the reach |v| t to be inactive. */
    void setReachMargin(double margin);
    double getReachMargin() const { return reachMargin; }
    /** Zero the total momentum at every collision step (default false). */
    void setMomentumRemoval(bool enabled) { momentumRemoval = enabled; }
    bool getMomentumRemoval() const { return momentumRemoval; }
    /** Debug mode (default off): at every step, count the inactive particles with w > 0 or inside the buffer
     *  (there should be none); O(N) per step. */
    void setDebugChecks(bool enabled) { debugChecks = enabled; }
    bool getDebugChecks() const { return debugChecks; }
    /** Whether the System's forces other than the plugin's act only on the solute of its WeightedLJForce
     *  (default false). Then they no longer stop the streaming: the solute is integrated at every step
     *  wherever it is, those forces are evaluated through the Context (with the plugin forces suspended)
     *  and applied to the integrated particles, and the rest streams as without them. The caller vouches
     *  for the restriction: openmm_mpc's solvate restricts every force of the solute to the solute. A
     *  CMMotionRemover still makes every particle integrated. */
    void setForeignForcesOnSolute(bool enabled) { foreignForcesOnSolute = enabled; }
    bool getForeignForcesOnSolute() const { return foreignForcesOnSolute; }
    /** The solute's own forces as a System of its particles alone: particles[k] is the Context's particle
     *  that is its particle k (each once). With setForeignForcesOnSolute(true), the foreign forces are then
     *  evaluated in a private Context over this System on the Reference platform instead of through the
     *  Context, whose every force evaluation costs in proportion to all N particles and, on the CPU
     *  platform, wake-ups of its thread pool (even with one thread). Meant for a small solute without
     *  reciprocal-space forces (Ewald, PME), which would be slow on Reference. The System is copied. The caller vouches that its forces on the solute are the Context's foreign ones
     *  (as openmm_mpc's solvate makes them); the first step that uses it checks that at the current
     *  positions (every force within 1e-4 of the largest), and where they differ the integrator evaluates
     *  the foreign forces through the Context instead, which usesSoluteContext() then reports. */
    void setSoluteSystem(const OpenMM::System& system, const std::vector<int>& particles);
    bool hasSoluteSystem() const { return soluteSystem != nullptr; }
    /** The System given to setSoluteSystem (an exception where there is none). */
    const OpenMM::System& getSoluteSystem() const;
    const std::vector<int>& getSoluteSystemParticles() const { return soluteSystemParticles; }
    /** The same System shared (for the platforms' kernels, which keep it while their private Context lives);
     *  null where none was set. */
    std::shared_ptr<const OpenMM::System> getSoluteSystemPointer() const { return soluteSystem; }
    /** Whether the last step() call evaluated the foreign forces in the solute System's private Context. */
    bool usesSoluteContext() const;
    /** Advance by ``steps`` MD steps; on return every particle's position and velocity are current. */
    void step(int steps);
    /** Diagnostics of the last step() call in the Context (all zero before): whether the streaming
     *  applied, the active count at the last selection (integrated every step) and how many of them
     *  may feel a force (the others are active only for the thermostat passes and drift), the number
     *  of selections, and the violations counted since the Context was created (debug mode). */
    bool usesStreaming() const;
    int getNumActiveParticles() const;
    int getNumForcedParticles() const;
    long long getNumSelections() const;
    long long getNumViolations() const;
protected:
    void initialize(OpenMM::ContextImpl& context);
    void cleanup();
    std::vector<std::string> getKernelNames();
    double computeKineticEnergy();
    double getVelocityTimeOffset() const { return getStepSize() / 2; }
    void createCheckpoint(std::ostream& stream) const;
    void loadCheckpoint(std::istream& stream);
private:
    StreamingDiagnostics diagnostics() const;
    bool hasKernel = false;
    double reachMargin = 0.01;
    bool momentumRemoval = false, debugChecks = false, foreignForcesOnSolute = false;
    std::shared_ptr<const OpenMM::System> soluteSystem; ///< immutable once set: a Context may hold a reference
    std::vector<int> soluteSystemParticles;
    OpenMM::Kernel kernel;
};

/**
 * Registers the integrator's kernel with the Reference and CPU platforms that are loaded and lack it.
 * The constructor calls it, so a Context can be created right after; calling it again is harmless.
 */
void registerStreamingKernels();

} // namespace OpenMMMPC

#endif
