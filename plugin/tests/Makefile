# C++ tests of the plugin, in the layout of OpenMM's plugins: one Test<Force>.cpp per force and
# TestSerialization.cpp, built from every plugin source (all but the Python glue) against the
# headers and libOpenMM of the openmm wheel; the LJ kernel's own tests are in lj/.
#   make -C plugin/tests test OPENMM=<site-packages>/OpenMM.libs
OPENMM ?= /work/venv/lib/python3.11/site-packages/OpenMM.libs
PYTHON ?= /work/venv/bin/python
CXX ?= g++
# As setup.py builds the plugin: no fused multiply-adds (the collision rounds as NumPy does), no -ffast-math.
CXXFLAGS ?= -O2 -std=c++17 -ffp-contract=off -fPIC -Wall -Wextra -Wno-unused-parameter -Wno-psabi -pthread
PLUGIN := ..
BUILD := build
PARTS := $(PLUGIN)/openmmapi $(PLUGIN)/platforms/cpu $(PLUGIN)/serialization
INC := $(addprefix -I,$(addsuffix /include,$(PARTS))) -isystem $(OPENMM)/include
SOURCES := $(foreach part,$(PARTS),$(wildcard $(part)/src/*.cpp))
HEADERS := $(foreach part,$(PARTS),$(wildcard $(part)/include/*.h $(part)/include/internal/*.h $(part)/src/*.h))
OBJECTS := $(patsubst $(PLUGIN)/%.cpp,$(BUILD)/%.o,$(SOURCES))
TESTS := TestMPCCollisionForce TestBufferForce TestBufferNetForce TestBufferMotionCorrection TestWeightedLJForce TestSerialization TestSphereGeometry TestStreamingIntegrator
LIBS := -L$(OPENMM)/lib -lOpenMM -Wl,-rpath,$(OPENMM)/lib

all: $(addprefix $(BUILD)/,$(TESTS))

$(BUILD)/%.o: $(PLUGIN)/%.cpp $(HEADERS)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(INC) -c $< -o $@

# the objects themselves, not an archive: an archive would drop the proxies' static registration
$(BUILD)/Test%: Test%.cpp TestUtilities.h $(OBJECTS)
	$(CXX) $(CXXFLAGS) $(INC) $< $(OBJECTS) -o $@ $(LIBS)

$(BUILD)/TestBufferNetForce: BufferNetForceChecks.h # shared with opencl/TestOpenCLBufferForce.cpp

test: all
	@for t in $(TESTS); do ./$(BUILD)/$$t || exit 1; done
	$(MAKE) -C lj test OPENMM=$(OPENMM) PYTHON=$(PYTHON)
	$(MAKE) -C opencl test OPENMM=$(OPENMM) PYTHON=$(PYTHON)

clean:
	rm -rf $(BUILD)
	$(MAKE) -C lj clean
	$(MAKE) -C opencl clean

# kept between builds (make would delete them as intermediates of the pattern rules, and rebuild them all)
.SECONDARY: $(OBJECTS)

.PHONY: all test clean
