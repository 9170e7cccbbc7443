# Tessera: the two commands of the README, and the benchmarks.
#   make demo   install what is missing, build, start the server with a demo job
#   make test   install what is missing, build, run every test (ctest)
#   make bench  the speed-vs-accuracy benchmarks (BENCH_QUICK=1, BENCH_OUT=DIR,
#               BENCH_BEFORE_WORKER=PATH: an older tessera-worker, compared side by side)
#   make test-sanitize  ASan + UBSan: wire/service unit tests, fuzz replays, the server under the HTTP-facing tests
#   make fuzz       the libFuzzer targets of tests/fuzz, FUZZ_SECONDS each (FUZZ_TARGETS=...)
#   make fuzz-smoke the same for FUZZ_SMOKE_SECONDS each, from the seeds, a fixed seed (CI runs it)
#   make test-containers  docker/compose.yaml's farm in podman containers, images from Debian packages (CI runs it)
BUILD ?= build
JOBS ?= $(shell nproc)
BENCH_OUT ?= $(BUILD)/bench
SANITIZE_BUILD ?= build-sanitize
PYTHON ?= /usr/bin/python3
SANITIZE_TESTS ?= test_http_limits.py test_csrf.py test_scopes.py test_quotas.py test_decoded_limits.py \
  test_events.py test_jobs.py test_auth.py test_assets.py test_hostile_input.py
PACKAGES := $(shell awk '!/^\#/ && NF {print $$1}' docker/debian-packages.txt)
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 600
FUZZ_SMOKE_SECONDS ?= 25
FUZZ_TARGETS ?= fuzz_gltf_loader fuzz_probe_reader fuzz_image_parity fuzz_job_spec fuzz_pipe_framing fuzz_redis_wire fuzz_http_request
# Only the fuzz build needs them (libFuzzer is clang's): not in docker/debian-packages.txt.
FUZZ_PACKAGES := clang-15 libfuzzer-15-dev

.PHONY: all deps fuzz-deps browser-deps contract-deps build test test-sanitize test-containers fuzz-build fuzz fuzz-smoke demo bench clean

all: build

# Installs the Debian packages of $(1) that are missing (apt-get update first), as root or with sudo.
# nodejs and npm count as present when `node` and `npm` run (e.g. NodeSource's
# nodejs, which bundles npm and conflicts with Debian's npm package).
define install_packages
	@missing=$$(for p in $(1); do \
	  case $$p in nodejs) command -v node >/dev/null && continue;; npm) command -v npm >/dev/null && continue;; esac; \
	  dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; elif command -v sudo >/dev/null; then SUDO=sudo; \
	  else echo "error: missing Debian packages ($$missing) and not root: install them first" >&2; exit 1; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi
endef

deps:
	$(call install_packages,$(PACKAGES))

fuzz-deps: deps
	$(call install_packages,$(FUZZ_PACKAGES))

# playwright-core for the browser test, pinned by tests/browser/package-lock.json.
browser-deps: deps
	@[ -d tests/browser/node_modules/playwright-core ] || (cd tests/browser && npm ci --no-audit --no-fund --silent)

# Schemathesis for the OpenAPI contract test, pinned by tests/contract/requirements.txt.
contract-deps: deps
	@tests/contract/setup_venv.sh

build: deps browser-deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS)

# contract-deps first: configuring registers the contract test only where its venv is.
test: contract-deps build
	cd $(BUILD) && ctest --output-on-failure --timeout 900 -j $(JOBS)

# tessera-server built with AddressSanitizer and UndefinedBehaviorSanitizer
# (either stops the server at its first finding, and the test with it), run
# under the end-to-end tests that speak HTTP to it, and the browser test;
# before them the wire and service unit tests and the fuzz targets' replays,
# built the same way (the render tests, the CPU-heavy part of the suite, are
# left to make test so that CI keeps to its time). Its
# workers and validator (tessera-validate) are the release build's: a sanitized validator cannot
# run under the memory limit it gets (ASan reserves terabytes of address space).
test-sanitize: build
	cmake -S . -B $(SANITIZE_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTESSERA_LTO=OFF \
	  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer" \
	  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
	cmake --build $(SANITIZE_BUILD) -j $(JOBS) --target tessera-server proto_tests service_tests $(addsuffix _replay,$(FUZZ_TARGETS))
	cd $(SANITIZE_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan.supp UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -R '^(proto|service|fuzz)\.'
	rm -rf $(SANITIZE_BUILD)/e2e-bin && mkdir -p $(SANITIZE_BUILD)/e2e-bin
	cp $(SANITIZE_BUILD)/bin/tessera-server $(SANITIZE_BUILD)/e2e-bin/
	ln -s $(abspath $(BUILD))/bin/tessera-worker $(SANITIZE_BUILD)/e2e-bin/tessera-worker
	ln -s $(abspath $(BUILD))/bin/tessera-validate $(SANITIZE_BUILD)/e2e-bin/tessera-validate
	cd tests/e2e && TESSERA_BIN_DIR=$(abspath $(SANITIZE_BUILD))/e2e-bin TESSERA_SCENES_DIR=$(abspath $(BUILD))/scenes \
	  TESSERA_SOURCE_DIR=$(CURDIR) TESSERA_TEST_TMP=$(abspath $(SANITIZE_BUILD))/test-tmp TESSERA_SHARED_DATA=$(CURDIR)/../shared/data \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  $(PYTHON) -m pytest -q -p no:cacheprovider $(SANITIZE_TESTS)
	TESSERA_BIN_DIR=$(abspath $(SANITIZE_BUILD))/e2e-bin TESSERA_SCENES_DIR=$(abspath $(BUILD))/scenes \
	  TESSERA_TEST_TMP=$(abspath $(SANITIZE_BUILD))/test-tmp ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 node --test tests/browser/page_test.mjs

# docker/compose.yaml's farm in containers (tests/containers/run.sh): podman,
# podman-compose and Debian-made base images under $(BUILD)/containers, the
# images built with this build's binaries (BINARIES=prebuilt: compiling inside
# the image would take 10+ minutes), then a job rendered, scaled, a worker
# killed, stopped and brought up again. Not in ctest: it needs root and minutes.
# Skips, saying why, where containers cannot run.
test-containers: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release
	cmake --build $(BUILD) -j $(JOBS) --target tessera-server tessera-worker tessera-validate web scenes
	tests/containers/run.sh $(BUILD)

# The libFuzzer targets (tests/fuzz) in their own build folder: clang,
# everything instrumented, ASan + UBSan, any finding fatal. Inputs that fail
# go to $(FUZZ_BUILD)/fuzz/artifacts/TARGET/, the corpora grow in
# $(FUZZ_BUILD)/fuzz/corpus/TARGET/ (the seeds in tests/fuzz/corpus stay as they are).
fuzz-build: fuzz-deps
	cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTESSERA_LTO=OFF -DTESSERA_FUZZ=ON \
	  -DBUILD_TESTING=OFF -DCMAKE_C_COMPILER=clang-15 -DCMAKE_CXX_COMPILER=clang++-15
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers

fuzz: fuzz-build
	tests/fuzz/run_fuzzers.sh $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_TARGETS)

fuzz-smoke: fuzz-build
	FUZZ_SEED=1 FUZZ_FRESH=1 tests/fuzz/run_fuzzers.sh $(FUZZ_BUILD) $(FUZZ_SMOKE_SECONDS) $(FUZZ_TARGETS)

# Starts the server on 127.0.0.1:8080, uploads the demo scene and probe, submits a job, prints the URL.
demo: build
	server/scripts/demo.sh $(BUILD)

bench: build
	BENCH_QUICK=$(BENCH_QUICK) BENCH_OUT=$(BENCH_OUT) BENCH_BEFORE_WORKER=$(BENCH_BEFORE_WORKER) bench/run.sh $(BUILD)

clean:
	rm -rf $(BUILD)
