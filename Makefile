# raygrasp — the two set-up commands are `make demo` and `make test` (see README.md).
# Both install the Debian packages they need (as root, when missing), build, and run.

BUILD       ?= build
JOBS        ?= $(shell nproc)
CMAKE_FLAGS ?=
SUDO        := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

DEB_PACKAGES := build-essential cmake ninja-build ccache pkg-config \
  libeigen3-dev libqhull-dev libtbb-dev libembree-dev libassimp-dev \
  libfcl-dev liboctomap-dev liburdfdom-dev libyaml-cpp-dev \
  libpcl-dev libopencv-dev libpng-dev nlohmann-json3-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev parallel libcgal-dev clang-format

.PHONY: all deps clang-deps configure san-configure build test test-asan fuzz demo bench clean

all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make: installing Debian packages:" $$missing; \
	  $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) > /dev/null

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# One sanitized tree ($(BUILD)-asan, clang) serves both: the whole test suite under
# AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer), and the libFuzzer targets.
# -O1 with line tables keeps the build and the run short enough for CI; benchmarks are skipped.
# abort_on_error: a finding in a child raygrasp process kills it with SIGABRT, so a CLI test that
# accepts exit 1 ("nothing found") cannot mistake a sanitizer report for a result.
# print_suppressions=0: a used (third-party) leak suppression would otherwise add a report block
# to stderr, which the CLI tests that demand exactly one stderr line would count.
SAN_BUILD   := $(BUILD)-asan
SAN_CFLAGS  := -O1 -gline-tables-only -DNDEBUG
SAN_ENV     := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
               LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/sanitizers/lsan.supp:print_suppressions=0 \
               UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:abort_on_error=1:suppressions=$(CURDIR)/scripts/sanitizers/ubsan.supp
CLANG_PACKAGES := clang libclang-rt-14-dev lld

clang-deps: deps
	@missing=$$(for p in $(CLANG_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make: installing Debian packages:" $$missing; \
	  $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi

san-configure: clang-deps
	@cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$(SAN_CFLAGS)" "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$(SAN_CFLAGS)" \
	  -DRAYGRASP_SANITIZE=ON -DRAYGRASP_FUZZ=ON -DRAYGRASP_BENCHMARKS=OFF $(CMAKE_FLAGS) > /dev/null

test-asan: san-configure
	cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j $(JOBS) --timeout 900

# libFuzzer targets on scratch copies of their seed corpora, deterministically: a fixed seed and
# a fixed number of inputs per target (~30 s each, table in scripts/fuzz.sh); FUZZ_CAP_SECONDS
# only caps a slow machine. `make fuzz FUZZ_RUNS=-1 FUZZ_CAP_SECONDS=300` explores 5 min each.
FUZZ_CAP_SECONDS ?= 90
fuzz: san-configure
	cmake --build $(SAN_BUILD) -j $(JOBS) --target fuzzers
	./scripts/fuzz.sh $(SAN_BUILD) $(FUZZ_CAP_SECONDS)

bench: build
	./scripts/bench.sh $(BUILD)

demo: build
	./scripts/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD)
