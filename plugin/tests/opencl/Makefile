# C++ test of BufferForce on OpenMM's OpenCL platform, where it runs the device kernel; built from
# platforms/common and platforms/opencl against the wheel's libOpenMMOpenCL. Without CL/cl.h or an
# OpenCL platform it says so and passes,
# unless OPENMM_MPC_REQUIRE_OPENCL=1 (CI).
#   make -C plugin/tests/opencl test OPENMM=<site-packages>/OpenMM.libs PYTHON=<python>
OPENMM ?= /work/venv/lib/python3.11/site-packages/OpenMM.libs
PYTHON ?= python3
CXX ?= g++
CXXFLAGS ?= -O2 -std=c++17 -ffp-contract=off -fPIC -Wall -Wextra -Wno-unused-parameter -Wno-psabi \
            -Wno-ignored-attributes -Wno-deprecated-declarations -pthread
PLUGIN := ../..
BUILD := build
INC := -I$(PLUGIN)/openmmapi/include -I$(PLUGIN)/platforms/common/include -I$(PLUGIN)/platforms/common/src \
       -I$(PLUGIN)/platforms/opencl/include -I$(PLUGIN)/platforms/cpu/src -I$(PLUGIN)/platforms/cpu/include -isystem $(OPENMM)/include
# the buffer force on the CPU side (the reference the device kernel is compared with), the device side
SOURCES := $(addprefix $(PLUGIN)/openmmapi/src/,BufferForce.cpp BufferForceImpl.cpp DeviceOrHostForceImpl.cpp ImplUtilities.cpp WeightSource.cpp) \
           $(wildcard $(PLUGIN)/platforms/common/src/*.cpp) $(wildcard $(PLUGIN)/platforms/opencl/src/*.cpp)
KERNELS := $(wildcard $(PLUGIN)/platforms/common/src/kernels/*.cc)
LIBS := -L$(OPENMM)/lib -L$(OPENMM)/lib/plugins -lOpenMM -lOpenMMOpenCL -lOpenCL \
        -Wl,-rpath,$(OPENMM)/lib -Wl,-rpath,$(OPENMM)/lib/plugins
HAVE_OPENCL := $(shell test -f /usr/include/CL/cl.h -a -f $(OPENMM)/lib/plugins/libOpenMMOpenCL.so && echo yes)

ifeq ($(HAVE_OPENCL),yes)
test: $(BUILD)/TestOpenCLBufferForce
	OPENMM_PLUGIN_DIR=$(OPENMM)/lib/plugins ./$(BUILD)/TestOpenCLBufferForce
else
test:
	@if [ -n "$$OPENMM_MPC_REQUIRE_OPENCL" ] && [ "$$OPENMM_MPC_REQUIRE_OPENCL" != 0 ]; then \
	    echo "OPENMM_MPC_REQUIRE_OPENCL is set but CL/cl.h or libOpenMMOpenCL.so is missing"; exit 1; fi
	@echo "OpenCL kernel tests skipped: CL/cl.h or $(OPENMM)/lib/plugins/libOpenMMOpenCL.so is missing"
endif

$(BUILD)/CommonMPCKernelSources.cpp: $(KERNELS) $(PLUGIN)/platforms/device_build.py
	@mkdir -p $(BUILD)
	$(PYTHON) $(PLUGIN)/platforms/device_build.py $(BUILD) > /dev/null

$(BUILD)/TestOpenCLBufferForce: TestOpenCLBufferForce.cpp $(SOURCES) $(BUILD)/CommonMPCKernelSources.cpp \
                                ../BufferNetForceChecks.h ../TestUtilities.h
	$(CXX) $(CXXFLAGS) $(INC) $(filter %.cpp,$^) -o $@ $(LIBS)

clean:
	rm -rf $(BUILD)

.PHONY: test clean
