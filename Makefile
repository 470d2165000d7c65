# The README's two commands: `make demo` and `make test`. Each installs the Debian packages it
# needs when they are missing (tools/install-deps.sh, quick when all are there), configures,
# builds and runs.
BUILD ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

# Tests that open GLFW windows need an X server; without one, run them under Xvfb.
ifeq ($(DISPLAY),)
XRUN = xvfb-run -a -s "-screen 0 1920x1200x24"
else
XRUN =
endif

.PHONY: all deps configure build test demo cast-survey sanitize bench clean fuzz fuzz-build fuzz-corpus \
  soak-runtime soak-daemon

all: build

deps:
	@./tools/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && $(XRUN) ctest --output-on-failure -j $(JOBS) --timeout 1500

demo: build
	@./tools/demo.sh $(BUILD) out/demo

# The seeded cast (docs/actors.md) through the studio and scored against its ground truth
# (docs/skeletons.md, "The cast"); MUGEN_CAST_SEEDS, MUGEN_CAST_FRAMES, MUGEN_CAST_LINK choose.
cast-survey: build
	@./tools/cast_survey.sh $(BUILD) out/cast

# The unit tests again under AddressSanitizer and UndefinedBehaviorSanitizer. Test suites whose
# names end in Integration are whole-pipeline runs and are left to `make test`. At -O1 GCC 12
# warns falsely that std::regex's internal std::function may be used uninitialized (core's two
# regexes, 22 times); the Release build keeps that warning.
sanitize: deps
	@cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=None \
	  -DCMAKE_CXX_FLAGS="-O1 -g1 -Wno-maybe-uninitialized" \
	  -DMUGEN_SANITIZE=ON -DMUGEN_BUILD_BENCH=OFF >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	# Leak checking is off: Mesa's EGL/GL driver keeps allocations until exit by design. OpenCV
	# asks for huge buffers when fed corrupted headers (the damage tests do that); with
	# allocator_may_return_null it gets null and throws, as it does without ASan.
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:allocator_may_return_null=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(XRUN) ctest --output-on-failure -j $(JOBS) -E 'Integration' --timeout 1500

bench: build
	@for b in $(BUILD)/tests/bench/*_bench; do echo "== $$b"; $$b; done

# libFuzzer harnesses (tests/fuzz, docs/reliability.md): clang-14 with ASan and UBSan, built
# apart from the product from only the sources they reach. `make fuzz FUZZ_SECONDS=N` runs each
# harness N seconds on its seed corpus; `make fuzz-corpus` writes the seeds again.
fuzz-build: deps
	@cmake -S tests/fuzz -B $(FUZZ_BUILD) -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS)

fuzz: fuzz-build
	@FUZZ_JOBS=$(JOBS) tests/fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

fuzz-corpus: fuzz-build
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target make_corpus
	# corpus/take_record/ holds records written by the take writer's codecs and is kept.
	find tests/fuzz/corpus -mindepth 1 -maxdepth 1 ! -name take_record -exec rm -rf {} +
	ASAN_OPTIONS=detect_leaks=0 $(FUZZ_BUILD)/make_corpus . tests/fuzz/corpus

# Soak runs (tests/soak, docs/reliability.md "Soak runs"), kept out of `make test`.
# soak-runtime plays SOAK_HOURS (over 1, the warm-up) simulated hours in random, then interactive mode;
# soak-daemon runs SOAK_SECONDS with fake GigE cameras, kill -9s and a filesystem filling up.
SOAK_HOURS ?= 24
SOAK_SECONDS ?= 600
SOAK_KILLS ?= 10
SOAK_OUT ?= out/soak
soak-runtime: build
	@mkdir -p $(SOAK_OUT)
	$(BUILD)/tests/soak/runtime_soak --mode random --hours $(SOAK_HOURS) --report $(SOAK_OUT)/runtime-random.json
	$(BUILD)/tests/soak/runtime_soak --mode interactive --hours $(SOAK_HOURS) --report $(SOAK_OUT)/runtime-interactive.json

soak-daemon: build
	@mkdir -p $(SOAK_OUT)
	$(BUILD)/tests/soak/daemon_soak --seconds $(SOAK_SECONDS) --kills $(SOAK_KILLS) --report $(SOAK_OUT)/daemon.json

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD)
