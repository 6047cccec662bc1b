#include "internal/ImplUtilities.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include <string>
#include <thread>

using namespace OpenMM;
using std::vector;

int OpenMMMPC::resolveThreads(ContextImpl& context, int requested) {
    if (requested > 0)
        return requested;
    Platform& platform = context.getPlatform();
    if (platform.getName() == "CPU") {
        try {
            int n = std::stoi(platform.getPropertyValue(context.getOwner(), "Threads"));
            if (n > 0)
                return n;
        }
        catch (...) {
        }
    }
    unsigned int n = std::thread::hardware_concurrency();
    return n > 0 ? (int) n : 1;
}

void OpenMMMPC::orthorhombicBox(ContextImpl& context, double box[3], const char* who) {
    Vec3 a, b, c;
    context.getPeriodicBoxVectors(a, b, c);
    if (a[1] != 0 || a[2] != 0 || b[0] != 0 || b[2] != 0 || c[0] != 0 || c[1] != 0)
        throw OpenMMException(std::string(who) + ": only rectangular periodic boxes are supported");
    box[0] = a[0]; box[1] = b[1]; box[2] = c[2];
}

void OpenMMMPC::checkWeights(const vector<double>& weights, int numParticles, const char* who) {
    if ((int) weights.size() != numParticles)
        throw OpenMMException(std::string(who) + ": the number of particle weights (" + std::to_string(weights.size()) +
                              ") differs from the number of particles (" + std::to_string(numParticles) + ")");
}

OpenMMMPC::RegionGeometry OpenMMMPC::geometryOf(const RegionSource& source) {
    if (!source.usesSphereGeometry())
        return RegionGeometry::slab(source.getSlabCenter(), source.getAtomisticWidth(), source.getBufferWidth());
    const std::vector<double> center = source.getSphereCenter();
    return RegionGeometry::ball(center.data(), source.getAtomisticRadius(), source.getBufferWidth());
}
