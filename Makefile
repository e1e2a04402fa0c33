# Everything a user needs: `make figures` and `make test` work on a fresh machine.
SHELL := /bin/bash
PY ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: setup lock test check lint figures report-png sweep record clean-cache bench slurm-up slurm-down slurm-status cert robustness consistent consistent-emulated

# Multirun targets (sweep, robustness) take a Hydra launcher: joblib (this machine) or slurm
# (a cluster, one job per point), e.g. make sweep LAUNCHER=slurm
#   LAUNCHER_ARGS="hydra.launcher.partition=cpu hydra.launcher.account=mylab"
LAUNCHER ?= joblib
LAUNCHER_ARGS ?=
# further Hydra overrides for a multirun target, e.g. EXTRA=profile=smoke
EXTRA ?=
launcher_defaults_joblib := hydra.launcher.n_jobs=2
# a multirun target's launcher overrides: $(BIN)/python -m pipeline -m ... $(launcher_overrides)
launcher_overrides = hydra/launcher=$(LAUNCHER) $(launcher_defaults_$(LAUNCHER)) $(LAUNCHER_ARGS) $(EXTRA)
# the checkout's one-node cluster (make slurm-up), used when it is up and SLURM_CONF is unset
export SLURM_LOCAL_DIR ?= $(CURDIR)/.slurm
slurm_env = if [ -z "$${SLURM_CONF:-}" ] && [ -f "$$SLURM_LOCAL_DIR/run/slurmctld.pid" ]; then \
  eval "$$(scripts/slurm-local.sh env)"; fi;

# Debian's chromium for the report page's browser test (tests/test_report.py; Playwright
# drives it, no browser is downloaded): installed by apt when missing (as root, or by
# `sudo -n`); where apt cannot, setup goes on and that test is skipped
install_chromium = command -v chromium >/dev/null || { \
  if [ "$$(id -u)" = 0 ]; then sudo=; else sudo="sudo -n"; fi; \
  command -v apt-get >/dev/null && $$sudo apt-get update -qq >/dev/null 2>&1 && \
  $$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1; } || \
  echo "make setup: chromium not installed (no apt, or not allowed): tests/test_report.py's browser test will skip"

setup: $(STAMP)
	@$(install_chromium)

$(STAMP): pyproject.toml requirements.lock
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet --require-hashes --no-deps -r requirements.lock
	$(BIN)/pip install --quiet --no-deps -e .
	$(BIN)/pip check
	@$(install_chromium)
	touch $(STAMP)

# the exact library versions of .venv with their sha256, which make setup installs
# (after a change to pyproject.toml: pip install the new ranges into .venv, then make lock)
lock: $(STAMP)
	$(BIN)/python scripts/lock.py

# two tiers: `make test` everything but the paper's full rerun (tests marked slow);
# `make check` the paper's claims on the full pipeline (reusing the cache make figures left)
# make test runs a worker per core, each test module whole in one worker (its module-scoped
# smoke runs are computed once); each worker keeps torch at one thread (tests/conftest.py)
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -n auto --dist loadfile

check: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/ruff check madqn pipeline tests benchmarks
	$(BIN)/lint-imports  # the layering (.importlinter): no upward import, no circle across it

figures: $(STAMP)
	$(BIN)/python -m pipeline stage=all

# the README's picture of the report page: figures/index.html in Debian's chromium
report-png: $(STAMP)
	UPDATE_REPORT_PNG=1 $(BIN)/python -m pytest -q tests/test_report.py -k browser

# the shield sensitivity grid as a Hydra multirun: one cached trajectory stage per point
sweep: $(STAMP)
	$(slurm_env) $(BIN)/python -m pipeline -m stage=trajectory jobs=1 \
	  shield.K_mm=0.5,1,1.5,2 shield.beta=0.05,0.075,0.1 $(launcher_overrides)

# the robustness map: every point of conf/robustness/default.yaml as a Hydra multirun
# (LAUNCHER=joblib locally, LAUNCHER=slurm through submitit), then one collecting run
# that writes figures/robustness.csv, fig_robustness and robustness.md
ROBUSTNESS_PROFILE ?= robustness
robustness: $(STAMP)
	$(slurm_env) $(BIN)/python -m pipeline -m stage=robustness profile=$(ROBUSTNESS_PROFILE) \
	  jobs=1 robustness.point=$$($(BIN)/python -m pipeline.results.robustness_map \
	  profile=$(ROBUSTNESS_PROFILE)) $(launcher_overrides)
	$(BIN)/python -m pipeline stage=robustness profile=$(ROBUSTNESS_PROFILE)

# the consistent twins (docs/pipeline.md): each wave's design points as a Hydra multirun
# (KMOC only; a wave's points come from the cached wave before it) until the match stops,
# then the members' claim stages as a multirun (+member=<id>, conf/member/ written by the
# match), then one collecting run that writes figures/consistent.*, fig_consistent and
# data/results/members/. Cached per point and member: a killed run resumes.
CONSISTENT_PROFILE ?= paper
# the twin family matched (readings item 23): quasi-static (the twin) or dynamic (MuJoCo)
FAMILY ?= quasi-static
family_args_quasi-static :=
family_args_dynamic := plant=mujoco consistent=dynamic
ifeq ($(filter $(FAMILY),quasi-static dynamic),)
$(error FAMILY=$(FAMILY): valid families are quasi-static and dynamic)
endif
hm_args = profile=$(CONSISTENT_PROFILE) $(family_args_$(FAMILY)) $(EXTRA)
hm_launcher = hydra/launcher=$(LAUNCHER) $(launcher_defaults_$(LAUNCHER)) $(LAUNCHER_ARGS)
consistent: $(STAMP)
	@set -e; w=1; while :; do \
	  points=$$($(BIN)/python -m pipeline.results.consistent_match wave $$w $(hm_args)); \
	  [ "$$points" != stop ] || break; \
	  if [ -n "$$points" ]; then \
	    $(slurm_env) $(BIN)/python -m pipeline -m stage=consistent $(hm_args) jobs=1 \
	      consistent.wave=$$w consistent.index=$$points $(hm_launcher); fi; \
	  w=$$((w + 1)); \
	done; \
	members=$$($(BIN)/python -m pipeline.results.consistent_match members $(hm_args)); \
	if [ -n "$$members" ]; then \
	  $(slurm_env) $(BIN)/python -m pipeline -m stage=consistent $(hm_args) \
	    +member=$$members $(hm_launcher); fi; \
	$(BIN)/python -m pipeline stage=consistent $(hm_args)

# readings item 22 (docs/pipeline.md): the same loop over the emulators' designs, seeded by
# item 21's committed points (run `make consistent` first), then its members e01...
# (+member=<id>) and the collecting run that writes figures/consistent_emulated.*,
# data/results/consistent_emulated_points.jsonl and data/results/members_emulated/
ce_args = $(hm_args) consistent.reading=emulated
consistent-emulated: $(STAMP)
	@set -e; w=1; while :; do \
	  points=$$($(BIN)/python -m pipeline.results.consistent_emulated_run wave $$w $(hm_args)); \
	  [ "$$points" != stop ] || break; \
	  if [ -n "$$points" ]; then \
	    $(slurm_env) $(BIN)/python -m pipeline -m stage=consistent $(ce_args) jobs=1 \
	      consistent.wave=$$w consistent.index=$$points $(hm_launcher); fi; \
	  w=$$((w + 1)); \
	done; \
	members=$$($(BIN)/python -m pipeline.results.consistent_emulated_run members $(hm_args)); \
	if [ -n "$$members" ]; then \
	  $(slurm_env) $(BIN)/python -m pipeline -m stage=consistent $(ce_args) \
	    +member=$$members $(hm_launcher); fi; \
	$(BIN)/python -m pipeline stage=consistent $(ce_args)

# serve the twin over TCP, run the hardware stages against it, write data/recorded/
record: $(STAMP)
	$(BIN)/python -m pipeline.engine.record_runs

# a one-node SLURM cluster for this checkout (root; Debian's slurm-wlm and munge), in .slurm/
slurm-up:
	scripts/slurm-local.sh up

slurm-down:
	scripts/slurm-local.sh down

slurm-status:
	scripts/slurm-local.sh status

clean-cache:
	rm -rf .cache

bench: $(STAMP)
	$(BIN)/python benchmarks/plant_step.py
	$(BIN)/python benchmarks/train_speed.py
	$(BIN)/python benchmarks/stack_speed.py
	$(BIN)/python benchmarks/link_latency.py

# a self-signed TLS pair for the robot server (docs/hardware.md, Security): CERT_SAN must name
# the host clients connect to, e.g. make cert CERT_SAN=DNS:robot-pc,IP:10.0.0.5
CERT_DIR ?= certs
CERT_SAN ?= DNS:localhost,IP:127.0.0.1
CERT_DAYS ?= 365
cert:
	mkdir -p $(CERT_DIR) && chmod 700 $(CERT_DIR)
	openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -sha256 \
	  -days $(CERT_DAYS) -subj /CN=madqn-robot-server -addext "subjectAltName=$(CERT_SAN)" \
	  -keyout $(CERT_DIR)/robot.key -out $(CERT_DIR)/robot.crt 2>/dev/null
	chmod 600 $(CERT_DIR)/robot.key
	openssl x509 -in $(CERT_DIR)/robot.crt -noout -fingerprint -sha256
