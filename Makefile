# erodem top-level commands. `make demo` and `make test` do all the set-up themselves.
JOBS ?= 2
BUILD ?= build
.PHONY: all bootstrap build build-tools test demo bench bench-flow accuracy equilibrium peer-check rate rev stability sanitize fuzz format clean
all: build
bootstrap:
	@scripts/bootstrap.sh
$(BUILD)/CMakeCache.txt: | bootstrap
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release
build: bootstrap $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)
build-tools: bootstrap $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS) --target tools
demo: build-tools
	$(MAKE) -f Makefile.runs CAMPAIGN=demo BIN=$(CURDIR)/$(BUILD)/bin
bench: build
	pipeline/bench/run_bench.sh $(BUILD)
# the flow on a 180k-sphere network (mirror tiling of a compacted state; `make rate` makes the
# default one) and k's error against the CG tolerance: README "Flow on the pore network"
FLOW_STATE ?= runs/rate/dense.h5
bench-flow: build-tools
	/usr/bin/python3 pipeline/bench/flow_large.py --bin $(BUILD)/bin --state $(FLOW_STATE) --out runs/bench-flow $(BENCH_FLOW_OPTS)
accuracy: build-tools
	/usr/bin/python3 pipeline/accuracy/accuracy.py --bin $(BUILD)/bin --out runs/accuracy --jobs $(JOBS) $(ACCURACY_OPTS)
equilibrium: build-tools
	/usr/bin/python3 pipeline/equilibrium/equilibrium.py --bin $(BUILD)/bin --out runs/equilibrium $(EQUILIBRIUM_OPTS)
peer-check: build-tools
	pipeline/peer/peer_check.sh $(BUILD)
rate: build-tools
	pipeline/rate/rate.sh $(BUILD) $(JOBS)
# the size study (README "Sample size (REV)"): replicates at several L/D_max, resumable, hours
rev: build-tools
	-$(MAKE) -k -f pipeline/rev/rev.mk BIN=$(CURDIR)/$(BUILD)/bin -j $(JOBS) $(REV_OPTS) stages
	$(MAKE) -f pipeline/rev/rev.mk BIN=$(CURDIR)/$(BUILD)/bin $(REV_OPTS) table
stability: build
	/usr/bin/python3 pipeline/stability/stability.py --bin $(BUILD)/bin --bench $(BUILD)/bench/bench_dem --out runs/stability $(STABILITY_OPTS)
# the whole suite under AddressSanitizer (leaks included) and UBSan, in its own build folder
SAN_BUILD ?= build-sanitize
sanitize: bootstrap
	cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DERODEM_SANITIZE=ON
	cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:check_initialization_order=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/lsan.supp \
	  ctest --output-on-failure -j $(JOBS) --timeout 3000 $(SANITIZE_CTEST_OPTS)
# libFuzzer on the readers for FUZZ_SECONDS (clang; findings under build-fuzz/fuzz-findings)
FUZZ_SECONDS ?= 300
fuzz: build-tools
	scripts/fuzz.sh $(BUILD) build-fuzz $(FUZZ_SECONDS)
format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')
clean:
	rm -rf $(BUILD)
