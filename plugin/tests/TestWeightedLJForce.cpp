// WeightedLJForce on the Reference platform against a brute-force minimum-image pair sum of
// w_i w_j f_LJ (energy w_i w_j (U(r) - U(rc))), in slab and per-particle mode, and its thread independence.

#include "TestUtilities.h"
#include "WeightedLJForce.h"
#include "internal/RegionWeight.h"
#include "openmm/Context.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/VerletIntegrator.h"
#include <memory>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

const double SIGMA = 0.34, EPSILON = 0.99774, CUTOFF = 0.85, SKIN = 0.05;
const Vec3 BOX(4.2, 2.1, 2.3);

/** Random positions at least 0.8 sigma apart (minimum image), unwrapped by up to one box length. */
vector<Vec3> randomPositions(int n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    vector<Vec3> positions;
    while ((int) positions.size() < n) {
        Vec3 r(uniform(rng) * BOX[0], uniform(rng) * BOX[1], uniform(rng) * BOX[2]);
        bool far = true;
        for (const Vec3& p : positions) {
            Vec3 d = r - p;
            for (int k = 0; k < 3; k++)
                d[k] -= BOX[k] * std::round(d[k] / BOX[k]);
            far = far && d.dot(d) > 0.64 * SIGMA * SIGMA;
        }
        if (far)
            positions.push_back(r + Vec3(BOX[0] * std::floor(3 * uniform(rng) - 1), 0, BOX[2] * (positions.size() % 2)));
    }
    return positions;
}

struct PairSum {
    vector<Vec3> forces;
    double energy = 0;
};

PairSum bruteForce(const vector<Vec3>& positions, const vector<double>& w) {
    PairSum sum;
    sum.forces.assign(positions.size(), Vec3());
    const double shift = 4 * EPSILON * (std::pow(SIGMA / CUTOFF, 12) - std::pow(SIGMA / CUTOFF, 6));
    for (size_t i = 0; i < positions.size(); i++)
        for (size_t j = i + 1; j < positions.size(); j++) {
            Vec3 d = positions[i] - positions[j];
            for (int k = 0; k < 3; k++)
                d[k] -= BOX[k] * std::round(d[k] / BOX[k]);
            const double r2 = d.dot(d);
            if (r2 >= CUTOFF * CUTOFF)
                continue;
            const double s6 = std::pow(SIGMA * SIGMA / r2, 3), ww = w[i] * w[j];
            sum.energy += ww * (4 * EPSILON * (s6 * s6 - s6) - shift);
            const Vec3 f = d * (ww * 24 * EPSILON * (2 * s6 * s6 - s6) / r2);
            sum.forces[i] += f;
            sum.forces[j] -= f;
        }
    return sum;
}

double rms(const vector<Vec3>& forces) {
    double s = 0;
    for (const Vec3& f : forces)
        s += f.dot(f);
    return std::sqrt(s / forces.size());
}

State evaluate(WeightedLJForce* force, const vector<Vec3>& positions) {
    std::unique_ptr<System> system(periodicSystem((int) positions.size(), 39.948, BOX));
    system->addForce(force);
    VerletIntegrator integrator(0.002);
    Context context(*system, integrator, Platform::getPlatformByName("Reference"));
    context.setPositions(positions);
    return context.getState(State::Forces | State::Energy);
}

/** Forces to 1e-10 of their rms, energy to 1e-10 of the number of pairs' energy scale: the two sums differ only in order and in how r^-6 is formed. */
void assertMatches(const PairSum& expected, const State& state) {
    const double scale = rms(expected.forces);
    for (size_t i = 0; i < expected.forces.size(); i++)
        for (int k = 0; k < 3; k++)
            ASSERT_NEAR_SCALED(expected.forces[i][k], state.getForces()[i][k], scale, 1e-10);
    ASSERT_NEAR_SCALED(expected.energy, state.getPotentialEnergy(), EPSILON * expected.forces.size(), 1e-10);
}

void testSphereWeightsAgainstBruteForce() {
    // Sphere of R = 0.35 nm and a 0.7 nm shell (to half the smallest edge) centred near a corner, so that the shell wraps through
    // the box faces: w from the minimum-image r, written here independently of RegionWeight.h.
    const vector<Vec3> positions = randomPositions(300, 2);
    const double center[3] = {0.2, 1.9, 1.2}, radius = 0.35, shell = 0.7;
    vector<double> w;
    int zero = 0, partial = 0, one = 0;
    for (const Vec3& p : positions) {
        double r2 = 0.0;
        for (int k = 0; k < 3; k++) {
            double d = p[k] - center[k];
            d -= BOX[k] * std::round(d / BOX[k]);
            r2 += d * d;
        }
        const double depth = (std::sqrt(r2) - radius) / shell;
        w.push_back(depth <= 0.0 ? 1.0 : depth >= 1.0 ? 0.0 : std::pow(std::cos(0.5 * M_PI * depth), 2));
        zero += w.back() == 0.0;
        one += w.back() == 1.0;
        partial += w.back() > 0.0 && w.back() < 1.0;
    }
    ASSERT(zero > 50 && partial > 30 && one > 0); // all three kinds of particle are there (shell: ~70 expected)
    WeightedLJForce* force = new WeightedLJForce(SIGMA, EPSILON, CUTOFF, SKIN);
    force->setSphereGeometry(center[0], center[1], center[2], radius, shell);
    ASSERT(force->usesGeometry() && force->usesSphereGeometry() && !force->usesSlabGeometry());
    assertMatches(bruteForce(positions, w), evaluate(force, positions));
}

void testSlabWeightsAgainstBruteForce() {
    const vector<Vec3> positions = randomPositions(300, 1);
    const RegionGeometry slab = RegionGeometry::slab(2.1, 1.0, 0.8);
    vector<double> w;
    int zero = 0, partial = 0;
    for (const Vec3& r : positions) {
        w.push_back(slab.weightAt(slab.distance(r[0], BOX[0])));
        zero += w.back() == 0.0;
        partial += w.back() > 0.0 && w.back() < 1.0;
    }
    ASSERT(zero > 50 && partial > 50); // all three kinds of particle are there
    WeightedLJForce* force = new WeightedLJForce(SIGMA, EPSILON, CUTOFF, SKIN);
    force->setSlabGeometry(2.1, 1.0, 0.8);
    const State state = evaluate(force, positions);
    assertMatches(bruteForce(positions, w), state);
    for (size_t i = 0; i < positions.size(); i++)
        if (w[i] == 0.0)
            ASSERT_EQUAL_VEC(Vec3(), state.getForces()[i], 0.0); // w = 0 particles do no work
}

void testParticleWeightsAgainstBruteForce() {
    const vector<Vec3> positions = randomPositions(250, 2);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    vector<double> w;
    for (size_t i = 0; i < positions.size(); i++)
        w.push_back(i % 7 == 0 ? 0.0 : uniform(rng));
    WeightedLJForce* force = new WeightedLJForce(SIGMA, EPSILON, CUTOFF, SKIN);
    force->setParticleWeights(w);
    assertMatches(bruteForce(positions, w), evaluate(force, positions));
}

void testThreadCountChangesOnlyTheSummationOrder() {
    const vector<Vec3> positions = randomPositions(300, 4);
    vector<double> w(positions.size(), 1.0);
    vector<State> states;
    for (int threads : {1, 2, 3}) {
        WeightedLJForce* force = new WeightedLJForce(SIGMA, EPSILON, CUTOFF, SKIN);
        force->setParticleWeights(w);
        force->setNumThreads(threads);
        states.push_back(evaluate(force, positions));
    }
    // per-thread buffers are reduced in thread order: only the order of ~50 additions per particle changes
    const double scale = rms(states[0].getForces());
    for (size_t t = 1; t < states.size(); t++) {
        for (size_t i = 0; i < positions.size(); i++)
            for (int k = 0; k < 3; k++)
                ASSERT_NEAR_SCALED(states[0].getForces()[i][k], states[t].getForces()[i][k], scale, 1e-13);
        ASSERT_NEAR_SCALED(states[0].getPotentialEnergy(), states[t].getPotentialEnergy(), EPSILON * positions.size(), 1e-13);
    }
}

/** Solute particles: own sigma, epsilon, w = 1 (their per-particle w ignored), LB mixing with the solvent weighted
 *  by the solvent's w, no solute-solute pairs; the solvent's pairs unchanged. */
void testSoluteAgainstBruteForce() {
    const vector<Vec3> positions = randomPositions(300, 5);
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    vector<double> w;
    for (size_t i = 0; i < positions.size(); i++)
        w.push_back(i % 5 == 0 ? 0.0 : uniform(rng));
    const vector<int> solute = {0, 5, 17, 33, 34, 120};
    const vector<double> sigmas = {0.30, 0.34, 0.42, 0.38, 0.0, 0.34}, epsilons = {0.5, 1.2, 0.8, 2.0, 0.0, 0.99774};
    vector<double> solventW(w);
    vector<char> isSolute(positions.size(), 0);
    for (int i : solute) {
        solventW[i] = 0.0;
        isSolute[i] = 1;
    }
    PairSum expected = bruteForce(positions, solventW);
    int pairs = 0;
    for (size_t k = 0; k < solute.size(); k++) {
        const int i = solute[k];
        const double sig = 0.5 * (sigmas[k] + SIGMA), eps = std::sqrt(epsilons[k] * EPSILON);
        const double shift = 4 * eps * (std::pow(sig / CUTOFF, 12) - std::pow(sig / CUTOFF, 6));
        for (size_t j = 0; j < positions.size(); j++) {
            if (isSolute[j])
                continue;
            Vec3 d = positions[i] - positions[j];
            for (int q = 0; q < 3; q++)
                d[q] -= BOX[q] * std::round(d[q] / BOX[q]);
            const double r2 = d.dot(d);
            if (r2 >= CUTOFF * CUTOFF)
                continue;
            pairs += w[j] > 0.0 && w[j] < 1.0;
            const double s6 = std::pow(sig * sig / r2, 3);
            expected.energy += w[j] * (4 * eps * (s6 * s6 - s6) - shift);
            const Vec3 f = d * (w[j] * 24 * eps * (2 * s6 * s6 - s6) / r2);
            expected.forces[i] += f;
            expected.forces[j] -= f;
        }
    }
    ASSERT(pairs > 50); // solute pairs with solvent of intermediate w are there
    WeightedLJForce* force = new WeightedLJForce(SIGMA, EPSILON, CUTOFF, SKIN);
    force->setParticleWeights(w);
    force->setSoluteParticles(solute, sigmas, epsilons);
    assertMatches(expected, evaluate(force, positions));
}

} // namespace

int main() {
    return runTests("TestWeightedLJForce", [] {
        testSlabWeightsAgainstBruteForce();
        testSphereWeightsAgainstBruteForce();
        testParticleWeightsAgainstBruteForce();
        testThreadCountChangesOnlyTheSummationOrder();
        testSoluteAgainstBruteForce();
    });
}
