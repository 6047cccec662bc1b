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
SRC := ../../src
BUILD := build
INC := -I$(SRC) -I$(OPENMM)/include

all: $(BUILD)/test_lj $(BUILD)/bench_lj

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/WeightedLJKernel.o: $(SRC)/WeightedLJKernel.cpp $(SRC)/WeightedLJKernel.h | $(BUILD)
	$(CXX) $(CXXFLAGS) $(INC) -c $< -o $@

$(BUILD)/test_lj: test_lj.cpp $(BUILD)/WeightedLJKernel.o $(SRC)/WeightedLJKernel.h
	$(CXX) $(CXXFLAGS) $(INC) test_lj.cpp $(BUILD)/WeightedLJKernel.o -o $@

$(BUILD)/bench_lj: bench_lj.cpp $(BUILD)/WeightedLJKernel.o $(SRC)/WeightedLJKernel.h
	$(CXX) $(CXXFLAGS) $(INC) bench_lj.cpp $(BUILD)/WeightedLJKernel.o -o $@

test: $(BUILD)/test_lj
	./$(BUILD)/test_lj
	OPENMM_MPC_LJ_NO_AVX2=1 ./$(BUILD)/test_lj
	./$(BUILD)/test_lj --dump $(BUILD)/dump_default.bin
	OPENMM_MPC_LJ_NO_AVX2=1 ./$(BUILD)/test_lj --dump $(BUILD)/dump_sse2.bin
	cmp $(BUILD)/dump_default.bin $(BUILD)/dump_sse2.bin && echo "AVX2 and SSE2 pair loops agree bitwise"

# interleaved kernel vs OpenMM NonbondedForce in one C++ process (links libOpenMM of the wheel)
$(BUILD)/bench_vs_openmm: bench_vs_openmm.cpp $(BUILD)/WeightedLJKernel.o $(SRC)/WeightedLJKernel.h
	$(CXX) $(CXXFLAGS) $(INC) -DWLJ_OPENMM_PLUGIN_DIR='"$(OPENMM)/lib/plugins"' bench_vs_openmm.cpp $(BUILD)/WeightedLJKernel.o -o $@ \
	    -L$(OPENMM)/lib -lOpenMM -Wl,-rpath,$(OPENMM)/lib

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
