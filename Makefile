# Makefile: the short way in, a thin wrapper over CMake; the build lives in build/.
# make | make demo | make check | make sanitize | make clean  (README.md has the details)

BUILD      ?= build
ASAN_BUILD ?= build-asan
BUILD_TYPE ?= RelWithDebInfo
JOBS       ?= 2
CMAKE      ?= cmake
CTEST      ?= ctest
SPOOL       = $(BUILD)/compiler/spool
MAKEFLAGS  += --no-print-directory                 # quiet CMake's own sub-makes

# The demo model: the clutch rig if it is there, else examples/demo.spool,
# else the first example. Override with make demo DEMO_MODEL=path.
DEMO_MODEL ?= $(firstword $(wildcard models/clutch_rig.spool examples/series_orifices.spool) \
                          $(sort $(wildcard examples/*.spool)))
DEMO_CSV   ?= $(BUILD)/demo.csv

.PHONY: all deps configure build demo check sanitize clean

all: build

# Install (as root) or name (otherwise) what is missing: scripts/packages.txt.
deps:
	@sh scripts/deps.sh

configure: deps
	$(CMAKE) -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

build: configure
	$(CMAKE) --build $(BUILD) -j $(JOBS)

check: build
	$(CTEST) --test-dir $(BUILD) --output-on-failure -j $(JOBS)

demo: build
	@if [ -z "$(DEMO_MODEL)" ] || [ ! -f "$(DEMO_MODEL)" ]; then \
	    echo "demo: no model to run (models/clutch_rig.spool, examples/*.spool)" >&2; exit 1; fi
	$(SPOOL) run "$(DEMO_MODEL)" --stop 2 --output "$(DEMO_CSV)"
	@echo "demo: first rows of the result:"
	@head -n 6 "$(DEMO_CSV)"
	@echo "demo: $(DEMO_MODEL) simulated for 2 s; the result is in $(DEMO_CSV)"

# The same tests with AddressSanitizer and UndefinedBehaviorSanitizer.
sanitize: deps
	$(CMAKE) -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DSPOOL_SANITIZE=ON
	$(CMAKE) --build $(ASAN_BUILD) -j $(JOBS)
	$(CTEST) --test-dir $(ASAN_BUILD) --output-on-failure -j $(JOBS)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
