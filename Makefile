# Makefile: the short way in, a thin wrapper over CMake; the build lives in build/.
# make | make demo [DEMO=ftp75] | make check | make sanitize | make clean  (README.md has the details)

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
DEMO_RT_CSV ?= $(BUILD)/demo-rt.csv
DEMO_HIL   ?= $(BUILD)/demo-hil
DEMO_SVG   ?= $(BUILD)/demo.svg
# The rig's pictures and tolerances; another model: every signal, the default tolerances.
comma      := ,
DEMO_SIGNALS ?= $(if $(findstring clutch_rig,$(DEMO_MODEL)),p_chamber$(comma)x_piston$(comma)q_valve)
DEMO_TOL   ?= $(if $(findstring clutch_rig,$(DEMO_MODEL)),models/clutch_rig_rt.tol)
# make demo DEMO=ftp75: the 4-speed automatic on the FTP-75 instead
# (models/at4_ftp75.spool, the first FTP75_STOP s, CVODE and the 1 ms step; scripts/demo_ftp75.sh).
DEMO       ?=
# seconds of the FTP-75; 1877 is the whole cycle (about 13 minutes under CVODE: README)
FTP75_STOP ?= 120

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
ifeq ($(DEMO),ftp75)
	sh scripts/demo_ftp75.sh "$(SPOOL)" "$(BUILD)/demo-ftp75" "$(FTP75_STOP)"
else ifneq ($(DEMO),)
	@echo "demo: no demo '$(DEMO)': make demo (the clutch rig) or make demo DEMO=ftp75" >&2; exit 1
else
	@if [ -z "$(DEMO_MODEL)" ] || [ ! -f "$(DEMO_MODEL)" ]; then \
	    echo "demo: no model to run (models/clutch_rig.spool, examples/*.spool)" >&2; exit 1; fi
	$(SPOOL) run "$(DEMO_MODEL)" --stop 2 --sample 1ms --rtol 1e-8 --atol 1e-10 --no-progress --output "$(DEMO_CSV)"
	@echo "demo: first rows of the result (CVODE, the full model):"
	@head -n 6 "$(DEMO_CSV)"
	@echo "demo: the real-time partition at 1 ms, its verification over the 2 s, and the HIL C code in $(DEMO_HIL)/:"
	$(SPOOL) report "$(DEMO_MODEL)" --step 1ms --horizon 2
	$(SPOOL) compile "$(DEMO_MODEL)" -o "$(DEMO_HIL)" --step 1ms --horizon 2
	$(SPOOL) run "$(DEMO_MODEL)" --solver rt --step 1ms --horizon 2 --stop 2 --sample 1ms --no-progress --output "$(DEMO_RT_CSV)"
	@echo "demo: the 1 ms step against CVODE inside the tolerance tube$(if $(DEMO_TOL), of $(DEMO_TOL)) (spool diff):"
	-$(SPOOL) diff "$(DEMO_CSV)" "$(DEMO_RT_CSV)" $(if $(DEMO_TOL),--tol "$(DEMO_TOL)")
	$(SPOOL) plot "$(DEMO_RT_CSV)" "$(DEMO_CSV)" $(if $(DEMO_SIGNALS),--signals "$(DEMO_SIGNALS)") -o "$(DEMO_SVG)"
	@echo "demo: $(DEMO_MODEL) simulated for 2 s: $(DEMO_CSV) (CVODE), $(DEMO_RT_CSV) (NAME_step at 1 ms), both in $(DEMO_SVG)"
endif

# The same tests with AddressSanitizer and UndefinedBehaviorSanitizer.
sanitize: deps
	$(CMAKE) -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DSPOOL_SANITIZE=ON
	$(CMAKE) --build $(ASAN_BUILD) -j $(JOBS)
	$(CTEST) --test-dir $(ASAN_BUILD) --output-on-failure -j $(JOBS)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
