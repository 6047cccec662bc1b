// The streaming integrator's part of a Context checkpoint: what a continuation needs (docs/theory.md §11),
// written only where the Context holds exactly what the last step() call left.

#include "StreamingStepKernel.h"
#include "openmm/OpenMMException.h"

using namespace OpenMM;
using namespace OpenMMMPC;
using std::vector;

namespace {

template <class T>
void writeValue(std::ostream& stream, const T& value) {
    stream.write((const char*) &value, sizeof(T));
}

template <class T>
void readValue(std::istream& stream, T& value) {
    stream.read((char*) &value, sizeof(T));
}

template <class T>
void writeVector(std::ostream& stream, const vector<T>& values) {
    writeValue(stream, (long long) values.size());
    if (!values.empty())
        stream.write((const char*) values.data(), sizeof(T) * values.size());
}

template <class T>
void readVector(std::istream& stream, vector<T>& values) {
    long long size;
    readValue(stream, size);
    values.resize(size);
    if (size > 0)
        stream.read((char*) values.data(), sizeof(T) * size);
}

const int CHECKPOINT_VERSION = 1;

} // namespace

void ReferenceStreamingStepKernel::createCheckpoint(std::ostream& stream) const {
    const bool valid = hasContinuation && data.stepCount == writtenStep && *data.positions == writtenPositions &&
                       *data.velocities == writtenVelocities;
    writeValue(stream, CHECKPOINT_VERSION);
    writeValue(stream, valid);
    if (!valid)
        return;
    writeValue(stream, writtenStep);
    writeValue(stream, selectionEnd);
    writeValue(stream, anchorStep);
    writeValue(stream, driftAnchorStep);
    writeValue(stream, writtenBox);
    writeVector(stream, active);
    writeVector(stream, forced);
    writeVector(stream, drifting);
    writeVector(stream, inactive);
    writeVector(stream, savedInactive);
    writeVector(stream, savedDrifting);
    writeVector(stream, writtenClearances); // plain data: regions, flags and extents
    // The state it belongs to, compared at the next step() as after any call (the Context tells the
    // integrator of its own loading only as a change of positions and velocities).
    writeVector(stream, writtenPositions);
    writeVector(stream, writtenVelocities);
}

void ReferenceStreamingStepKernel::loadCheckpoint(std::istream& stream) {
    int version;
    readValue(stream, version);
    if (version != CHECKPOINT_VERSION)
        throw OpenMMException("MPCStreamingIntegrator: unsupported checkpoint version");
    bool valid;
    readValue(stream, valid);
    hasContinuation = valid;
    if (!valid)
        return;
    readValue(stream, writtenStep);
    readValue(stream, selectionEnd);
    readValue(stream, anchorStep);
    readValue(stream, driftAnchorStep);
    readValue(stream, writtenBox);
    readVector(stream, active);
    readVector(stream, forced);
    readVector(stream, drifting);
    readVector(stream, inactive);
    readVector(stream, savedInactive);
    readVector(stream, savedDrifting);
    readVector(stream, writtenClearances);
    readVector(stream, writtenPositions);
    readVector(stream, writtenVelocities);
    previousForced.clear();
    subsetChanged = true; // the force subset's list belongs to whatever ran before the load
}
