# grasptool — every target installs what it needs first (system packages, then .venv).
# Idempotent: a second run only does the work itself.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
GT     := $(VENV)/bin/grasptool
STAMP  := $(VENV)/.installed
JOBS   ?= 2
QUICK  ?= 0
DEMO_CLOUD ?= clouds/spray_bottle_table.pcd
DEMO_OUT   := results/demo

.PHONY: all install system-deps demo test bench clouds reproduce clean help

all: demo

help:
	@echo "make demo       install, then segment + grasp a bundled cloud into $(DEMO_OUT)/"
	@echo "make test       install, then run the test suite"
	@echo "make bench      benchmarks (ratios against baselines) into results/bench/"
	@echo "make clouds     regenerate the bundled corpus under clouds/"
	@echo "make reproduce  every thesis table reproduction (QUICK=1 for a short run)"

system-deps:
	@bash scripts/install-system-deps.sh

# The venv is rebuilt when the project's metadata changes.
$(STAMP): pyproject.toml $(wildcard setup.py) scripts/system-packages.txt
	@bash scripts/install-system-deps.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "installing grasptool into $(VENV) (log: $(VENV)/install.log)"
	@$(PY) -m pip install -q --upgrade pip > $(VENV)/install.log 2>&1 && \
	  $(PY) -m pip install -e '.[test]' >> $(VENV)/install.log 2>&1 || \
	  { tail -40 $(VENV)/install.log; echo "install failed: see $(VENV)/install.log"; exit 1; }
	@touch $(STAMP)

install: system-deps $(STAMP)

demo: install
	@mkdir -p $(DEMO_OUT)
	$(GT) segment $(DEMO_CLOUD) -o $(DEMO_OUT)/object.pcd --log $(DEMO_OUT)/segment.mcap
	$(GT) cshape $(DEMO_OUT)/object.pcd -o $(DEMO_OUT)/grasps.json --log $(DEMO_OUT)/cshape.mcap
	$(GT) show $(DEMO_OUT)/grasps.json -o $(DEMO_OUT)/grasps.png --top 3
	@echo "demo outputs (open the .mcap files in Foxglove):"; ls -1 $(DEMO_OUT) | sed 's|^|  $(DEMO_OUT)/|'

# pytest exit 5 = no tests collected: said plainly, not hidden as a failure of set-up.
test: install
	@$(PY) -m pytest -q -n $(JOBS) --dist loadfile; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "no tests collected"; exit 0; fi; exit $$rc

bench: install
	@mkdir -p results/bench
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b --out results/bench || exit 1; done

clouds: install
	$(PY) -m grasptool.corpus.build --out clouds

clean:
	rm -rf results/demo results/bench .pytest_cache

# ---- reproductions: each adds its target to REPRODUCE_TARGETS above this line ----
REPRODUCE_TARGETS += reproduce-segment
# Object kept / table left by `segment` on every bundled table scene, against the sidecars.
reproduce-segment: install
	$(PY) -m grasptool.reports.segment_scores --corpus clouds --out results/tables/segment.md
# Thesis chapter 4 (boundary grasping): examples of Fig 4.3-4.20 -> results/tables/ch4_examples.md
REPRODUCE_TARGETS += reproduce-ch4
.PHONY: reproduce-ch4
reproduce-ch4: install
	$(PY) -m grasptool.reports.ch4_examples --corpus clouds --out results

# Thesis chapter 3 (PCA grasping): Table 3.1 (single view) and Table 3.4 (two cameras)
REPRODUCE_TARGETS += reproduce-table-3.1 reproduce-table-3.4
.PHONY: reproduce-table-3.1 reproduce-table-3.4
reproduce-table-3.1: install
	$(PY) -m grasptool.reports.table_3_1 --corpus clouds --out results/tables
reproduce-table-3.4: install
	$(PY) -m grasptool.reports.table_3_4 --corpus clouds --out results/tables

# Thesis chapter 6 (C-shape grasping): Table 6.5 (computing time, nine objects)
REPRODUCE_TARGETS += reproduce-table-6.5
.PHONY: reproduce-table-6.5
reproduce-table-6.5: install
	$(PY) -m grasptool.reports.table_6_5 --out results/tables

REPRODUCE_TARGETS ?=

# `make reproduce` runs every reproduction, then writes one browsable report.
reproduce: install $(REPRODUCE_TARGETS)
	$(PY) -m grasptool.reports.report --results results --out results/report/index.html
