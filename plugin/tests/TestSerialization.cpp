// XML round trips of the three forces through OpenMM's XmlSerializer. Nothing here registers the
// proxies: the library's static initializer must have done it.

#include "BufferForce.h"
#include "MPCCollisionForce.h"
#include "TestUtilities.h"
#include "WeightedLJForce.h"
#include "openmm/serialization/XmlSerializer.h"
#include <memory>
#include <sstream>
#include <string>

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

template <class T>
std::unique_ptr<T> roundTrip(const T& force) {
    std::stringstream buffer;
    XmlSerializer::serialize<Force>(&force, "Force", buffer);
    std::unique_ptr<Force> copy(XmlSerializer::deserialize<Force>(buffer));
    T* typed = dynamic_cast<T*>(copy.get());
    ASSERT(typed != nullptr);
    copy.release();
    return std::unique_ptr<T>(typed);
}

void assertSameWeightSource(const WeightSource& a, const WeightSource& b) {
    ASSERT_EQUAL(a.usesSlabGeometry(), b.usesSlabGeometry());
    ASSERT_EQUAL(a.getSlabCenter(), b.getSlabCenter());
    ASSERT_EQUAL(a.getAtomisticWidth(), b.getAtomisticWidth());
    ASSERT_EQUAL(a.getBufferWidth(), b.getBufferWidth());
    ASSERT(a.getParticleWeights() == b.getParticleWeights());
}

// Doubles are compared exactly: the XML holds them with enough digits to read back the same value.
void testMPCCollisionForce() {
    MPCCollisionForce force(0.7, 30, 2.2077860, 18446744073709551557ULL); // a seed above 2^63: all 64 bits kept
    force.setThermostat(true, 151.25);
    for (const std::string& name : force.getOptionNames())
        force.setOption(name, true);
    force.setThermostatPasses(4);
    force.setNumThreads(3);
    force.setSlabGeometry(2.45, 0.7, 0.9);
    force.setForceGroup(5);
    force.setName("collision");
    std::unique_ptr<MPCCollisionForce> copy = roundTrip(force);
    ASSERT_EQUAL(force.getCellSize(), copy->getCellSize());
    ASSERT_EQUAL(force.getCollisionInterval(), copy->getCollisionInterval());
    ASSERT_EQUAL(force.getRotationAngle(), copy->getRotationAngle());
    ASSERT_EQUAL(force.getSeed(), copy->getSeed());
    ASSERT_EQUAL(force.getThermostatEnabled(), copy->getThermostatEnabled());
    ASSERT_EQUAL(force.getThermostatTemperature(), copy->getThermostatTemperature());
    for (const std::string& name : force.getOptionNames())
        ASSERT_EQUAL(true, copy->getOption(name));
    ASSERT_EQUAL(force.getThermostatPasses(), copy->getThermostatPasses());
    ASSERT_EQUAL(force.getNumThreads(), copy->getNumThreads());
    ASSERT_EQUAL(force.getForceGroup(), copy->getForceGroup());
    ASSERT_EQUAL(force.getName(), copy->getName());
    assertSameWeightSource(force, *copy);
    force.setParticleWeights({0.0, 0.25, 1.0 / 3.0, 1.0}); // per-particle mode
    copy = roundTrip(force);
    assertSameWeightSource(force, *copy);
    ASSERT(copy->getNonCollidingParticles().empty());
    force.setNonCollidingParticles({4, 1, 2}); // a solute: never collides
    copy = roundTrip(force);
    ASSERT(copy->getNonCollidingParticles() == force.getNonCollidingParticles());
}

void assertSameSphere(const RegionSource& a, const RegionSource& b) {
    ASSERT(a.usesSphereGeometry() && b.usesSphereGeometry());
    ASSERT(a.getSphereCenter() == b.getSphereCenter());
    ASSERT_EQUAL(a.getAtomisticRadius(), b.getAtomisticRadius());
    ASSERT_EQUAL(a.getBufferWidth(), b.getBufferWidth());
}

void testSerializationOfTheSphere() {
    MPCCollisionForce collision(0.7, 30, 2.2, 7);
    collision.setSphereGeometry(1.0, 1.5, 2.0, 0.5, 1.0 / 3.0);
    std::unique_ptr<MPCCollisionForce> copy = roundTrip(collision);
    assertSameSphere(collision, *copy);
    ASSERT(copy->usesGeometry() && !copy->usesSlabGeometry());
    BufferForce buffer({7.0, -1.0, 2.0, 3.0, -4.0}, 0.0, 0.0, 0.0);
    buffer.setSphereGeometry(1.0, 1.5, 2.0, 0.5, 1.0);
    std::unique_ptr<BufferForce> bufferCopy = roundTrip(buffer);
    assertSameSphere(buffer, *bufferCopy);
    ASSERT(buffer.getTable() == bufferCopy->getTable());
    collision.setSlabGeometry(2.0, 1.0, 0.5); // back to a slab: the mode follows
    ASSERT(roundTrip(collision)->usesSlabGeometry() && !roundTrip(collision)->usesSphereGeometry());
}

void testBufferForce() {
    BufferForce force({0.1, -2.5, 1.0 / 7.0, 3e5}, 2.45, 0.7, 0.9);
    force.setForceGroup(2);
    force.setName("buffer");
    std::unique_ptr<BufferForce> copy = roundTrip(force);
    ASSERT(force.getTable() == copy->getTable());
    ASSERT_EQUAL(force.getSlabCenter(), copy->getSlabCenter());
    ASSERT_EQUAL(force.getAtomisticWidth(), copy->getAtomisticWidth());
    ASSERT_EQUAL(force.getBufferWidth(), copy->getBufferWidth());
    ASSERT_EQUAL(force.getForceGroup(), copy->getForceGroup());
    ASSERT_EQUAL(force.getName(), copy->getName());
    ASSERT_EQUAL(false, copy->getRemoveNetForce());
    force.setRemoveNetForce(true);
    ASSERT_EQUAL(true, roundTrip(force)->getRemoveNetForce());
}

void testRemoveNetForceIsWrittenOnlyWhenSet() {
    // Off, the XML has no removeNetForce: files written before the option existed read as off.
    BufferForce force({1.0, 2.0}, 3.0, 2.0, 1.0);
    std::stringstream off, on;
    XmlSerializer::serialize<Force>(&force, "Force", off);
    ASSERT(off.str().find("removeNetForce") == std::string::npos);
    force.setRemoveNetForce(true);
    XmlSerializer::serialize<Force>(&force, "Force", on);
    ASSERT(on.str().find("removeNetForce") != std::string::npos);
}

void testMotionCorrectionIsWrittenOnlyWhenSet() {
    BufferForce force({1.0, 2.0}, 3.0, 2.0, 1.0);
    std::stringstream off;
    XmlSerializer::serialize<Force>(&force, "Force", off);
    ASSERT(off.str().find("motionCorrectionTime") == std::string::npos);
    force.setMotionCorrection(0.35, 0.01, -0.02, 0.03);
    std::unique_ptr<BufferForce> copy = roundTrip(force);
    ASSERT_EQUAL(0.35, copy->getMotionCorrectionTime());
    for (int k = 0; k < 3; k++)
        ASSERT_EQUAL(force.getRegionVelocity()[k], copy->getRegionVelocity()[k]);
    ASSERT(copy->getMotionCorrectionTable().empty());
    std::stringstream withoutField;
    XmlSerializer::serialize<Force>(&force, "Force", withoutField);
    ASSERT(withoutField.str().find("MotionCorrectionTable") == std::string::npos);
    force.setMotionCorrectionTable({0.5, -1.25});
    std::unique_ptr<BufferForce> withField = roundTrip(force);
    ASSERT_EQUAL(2, (int) withField->getMotionCorrectionTable().size());
    ASSERT_EQUAL(0.5, withField->getMotionCorrectionTable()[0]);
    ASSERT_EQUAL(-1.25, withField->getMotionCorrectionTable()[1]);
}

void testCoreReachIsWrittenOnlyWhenSet() {
    BufferForce force({1.0, 2.0}, 3.0, 2.0, 1.0);
    std::stringstream off;
    XmlSerializer::serialize<Force>(&force, "Force", off);
    ASSERT(off.str().find("coreReach") == std::string::npos);
    ASSERT_EQUAL(0.0, roundTrip(force)->getCoreReach());
    force.setCoreReach(0.3);
    ASSERT_EQUAL(0.3, roundTrip(force)->getCoreReach());
}

void testWeightedLJForce() {
    WeightedLJForce force(0.34, 0.99774, 0.85, 0.05);
    force.setCapDistance(0.21);
    force.setNumThreads(2);
    force.setParticleWeights({1.0, 0.5, 0.0, 1e-9});
    force.setForceGroup(1);
    force.setName("lj");
    std::unique_ptr<WeightedLJForce> copy = roundTrip(force);
    ASSERT_EQUAL(force.getSigma(), copy->getSigma());
    ASSERT_EQUAL(force.getEpsilon(), copy->getEpsilon());
    ASSERT_EQUAL(force.getCutoff(), copy->getCutoff());
    ASSERT_EQUAL(force.getSkin(), copy->getSkin());
    ASSERT_EQUAL(force.getCapDistance(), copy->getCapDistance());
    ASSERT_EQUAL(force.getNumThreads(), copy->getNumThreads());
    ASSERT_EQUAL(force.getForceGroup(), copy->getForceGroup());
    ASSERT_EQUAL(force.getName(), copy->getName());
    assertSameWeightSource(force, *copy);
    force.setSlabGeometry(1.5, 1.0, 0.25); // back to slab mode: the stored weights stay, the mode changes
    copy = roundTrip(force);
    ASSERT(copy->usesSlabGeometry());
    ASSERT_EQUAL(force.getSlabCenter(), copy->getSlabCenter());
    ASSERT(copy->getSoluteIndices().empty());
    force.setSoluteParticles({3, 0}, {0.3, 0.42}, {0.5, 1.25}); // the solute: its indices, sigma and epsilon in order
    copy = roundTrip(force);
    ASSERT(copy->getSoluteIndices() == force.getSoluteIndices());
    ASSERT(copy->getSoluteSigmas() == force.getSoluteSigmas());
    ASSERT(copy->getSoluteEpsilons() == force.getSoluteEpsilons());
}

} // namespace

int main() {
    return runTests("TestSerialization", [] {
        testMPCCollisionForce();
        testBufferForce();
        testCoreReachIsWrittenOnlyWhenSet();
        testRemoveNetForceIsWrittenOnlyWhenSet();
        testMotionCorrectionIsWrittenOnlyWhenSet();
        testSerializationOfTheSphere();
        testWeightedLJForce();
    });
}
