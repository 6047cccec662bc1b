# Standalone build, tests and benchmark of the weighted LJ kernel.
#   make -C plugin/tests/lj test      # correctness tests (brute force comparison)
#   make -C plugin/tests/lj bench     # C++ benchmark, N = 32,000
#   make -C plugin/tests/lj bench-all # C++ benchmark + OpenMM NonbondedForce (CPU, 2 threads) on the same configuration
#   make -C plugin/tests/lj bench-vs-openmm  # kernel and NonbondedForce interleaved in one process (ratio)
OPENMM ?= /work/venv/lib/python3.11/site-packages/OpenMM.libs
PYTHON ?= /work/venv/bin/python
CXX ?= g++
# Portable x86-64 baseline; the pair loop dispatches to AVX2 at run time. No -march=native, no -ffast-math.
CXXFLAGS ?= -O3 -std=c++17 -ffp-contract=off -fPIC -Wall -Wextra -Wno-psabi -Wno-unused-function -pthread
CPU := ../../platforms/cpu
BUILD := build
INC := -I$(CPU)/include -I$(CPU)/src -I../../openmmapi/include -I$(OPENMM)/include
# The kernel's sources (neighbour list, pair loop, forces); it runs its threads on OpenMM's ThreadPool, so it links libOpenMM.
KERNEL_SRC := $(addprefix $(CPU)/src/,WeightedLJKernel.cpp LJNeighbourList.cpp LJPairLoop.cpp)
KERNEL_OBJ := $(patsubst $(CPU)/src/%.cpp,$(BUILD)/%.o,$(KERNEL_SRC))
KERNEL_HDR := $(wildcard $(CPU)/include/WeightedLJKernel.h $(CPU)/src/LJ*.h $(CPU)/src/WeightedLJKernelImpl.h $(CPU)/include/Parallel.h)
LIBS := -L$(OPENMM)/lib -lOpenMM -Wl,-rpath,$(OPENMM)/lib

all: $(BUILD)/test_lj $(BUILD)/bench_lj

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/%.o: $(CPU)/src/%.cpp $(KERNEL_HDR) | $(BUILD)
	$(CXX) $(CXXFLAGS) $(INC) -c $< -o $@

$(BUILD)/test_lj: test_lj.cpp $(KERNEL_OBJ)
	$(CXX) $(CXXFLAGS) $(INC) test_lj.cpp $(KERNEL_OBJ) -o $@ $(LIBS)

$(BUILD)/bench_lj: bench_lj.cpp $(KERNEL_OBJ)
	$(CXX) $(CXXFLAGS) $(INC) bench_lj.cpp $(KERNEL_OBJ) -o $@ $(LIBS)

test: $(BUILD)/test_lj
	./$(BUILD)/test_lj
	OPENMM_MPC_LJ_NO_AVX2=1 ./$(BUILD)/test_lj
	./$(BUILD)/test_lj --dump $(BUILD)/dump_default.bin
	OPENMM_MPC_LJ_NO_AVX2=1 ./$(BUILD)/test_lj --dump $(BUILD)/dump_sse2.bin
	cmp $(BUILD)/dump_default.bin $(BUILD)/dump_sse2.bin && echo "AVX2 and SSE2 pair loops agree bitwise"

# interleaved kernel vs OpenMM NonbondedForce in one C++ process (links libOpenMM of the wheel)
$(BUILD)/bench_vs_openmm: bench_vs_openmm.cpp $(KERNEL_OBJ)
	$(CXX) $(CXXFLAGS) $(INC) -DWLJ_OPENMM_PLUGIN_DIR='"$(OPENMM)/lib/plugins"' bench_vs_openmm.cpp $(KERNEL_OBJ) -o $@ $(LIBS)

bench-vs-openmm: $(BUILD)/bench_vs_openmm
	./$(BUILD)/bench_vs_openmm

bench: $(BUILD)/bench_lj
	./$(BUILD)/bench_lj

bench-all: $(BUILD)/bench_lj
	./$(BUILD)/bench_lj --write-config $(BUILD)/config32000.bin
	$(PYTHON) bench_openmm.py $(BUILD)/config32000.bin

clean:
	rm -rf $(BUILD)

.PHONY: all test bench bench-all bench-vs-openmm clean
