# raygrasp — the two set-up commands are `make demo` and `make test` (see README.md).
# Both install the Debian packages they need (as root, when missing), build, and run.

BUILD       ?= build
JOBS        ?= $(shell nproc)
CMAKE_FLAGS ?=
SUDO        := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

DEB_PACKAGES := build-essential cmake ninja-build ccache pkg-config \
  libeigen3-dev libqhull-dev libtbb-dev libembree-dev libassimp-dev \
  libfcl-dev liboctomap-dev liburdfdom-dev libyaml-cpp-dev \
  libpcl-dev libopencv-dev nlohmann-json3-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev parallel

.PHONY: all deps configure build test test-asan fuzz demo bench clean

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

# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer (second build dir).
test-asan: deps
	@cmake -S . -B $(BUILD)-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRAYGRASP_SANITIZE=ON -DRAYGRASP_BENCHMARKS=OFF > /dev/null
	cmake --build $(BUILD)-asan -j $(JOBS)
	cd $(BUILD)-asan && ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS)

# libFuzzer targets (clang), each run for FUZZ_SECONDS on a copy of its seed corpus.
FUZZ_SECONDS ?= 30
fuzz: deps
	@for p in clang libclang-rt-14-dev; do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || { $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends clang libclang-rt-14-dev; break; }; done
	@CC=clang CXX=clang++ cmake -S . -B $(BUILD)-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRAYGRASP_FUZZ=ON -DRAYGRASP_TESTS=OFF -DRAYGRASP_BENCHMARKS=OFF > /dev/null
	cmake --build $(BUILD)-fuzz -j $(JOBS)
	./scripts/fuzz.sh $(BUILD)-fuzz $(FUZZ_SECONDS)

bench: build
	./scripts/bench.sh $(BUILD)

demo: build
	./scripts/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD)
