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
# the same scene as its camera wrote it: optical frame, no pose (the quick start's input)
DEMO_SCENE ?= clouds/camera/spray_bottle_table_cam.pcd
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
	$(GT) grasp $(DEMO_SCENE) -o $(DEMO_OUT)/scene.json --log $(DEMO_OUT)/scene.mcap
	$(GT) segment $(DEMO_CLOUD) --method euclidean -o $(DEMO_OUT)/object.pcd --log $(DEMO_OUT)/segment.mcap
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
	$(PY) bench/summary.py --out results/bench

clouds: install
	$(PY) -m grasptool.corpus.build --out clouds
	$(PY) -m grasptool.corpus.camera_frame --corpus clouds --out clouds/camera

clean:
	rm -rf results/demo .pytest_cache

# ---- reproductions: each adds its target to REPRODUCE_TARGETS above this line ----
# QUICK=1: every reproduce-* target runs a short version and writes to a `*-quick` folder, never
# over a committed result (tests/test_reproduce_quick.py checks the plans against git).
IF_QUICK = $(if $(filter 1,$(QUICK)),$(1),$(2))
Q := $(call IF_QUICK,-quick,)
TABLES := results/tables$(Q)
REPRODUCE_TARGETS += reproduce-segment
# Object kept / table left by `segment` on every bundled table scene, against the sidecars.
reproduce-segment: install
	$(PY) -m grasptool.reports.segment_scores --corpus clouds --out $(TABLES)/segment.md
REPRODUCE_TARGETS += reproduce-segment-real
.PHONY: reproduce-segment-real
# Objects isolated per method on the real, labelled mOSD learn scenes (clouds/real/mosd_learn).
reproduce-segment-real: install
	$(PY) -m grasptool.reports.segment_real --data clouds/real/mosd_learn --corpus clouds --out $(TABLES)/segment_real.md $(call IF_QUICK,--quick)
# The choices of docs/segment.md measured again: LCCP's concavity tolerance and supervoxel seed,
# each value on the mOSD learn scenes and the bundled single objects (about 15 min on 2 cores).
.PHONY: reproduce-segment-sweep
reproduce-segment-sweep: install
	$(PY) -m grasptool.reports.segment_real --data clouds/real/mosd_learn --corpus clouds $(call IF_QUICK,--quick) \
	  --sweep lccp.concavity_tolerance_deg=10,20,30,40 --out $(TABLES)/segment_sweep_concavity.md
	$(PY) -m grasptool.reports.segment_real --data clouds/real/mosd_learn --corpus clouds $(call IF_QUICK,--quick) \
	  --sweep lccp.seed_resolution=0.025,0.035 --out $(TABLES)/segment_sweep_seed.md
REPRODUCE_TARGETS += reproduce-grasp-real
.PHONY: reproduce-grasp-real
# `grasptool grasp` end to end on the real mOSD learn scenes: each object's best grasp judged on the real points.
reproduce-grasp-real: install
	$(PY) -m grasptool.reports.grasp_real --data clouds/real/mosd_learn --out $(TABLES)/grasp_real.md $(call IF_QUICK,--quick)
# Thesis chapter 4 (boundary grasping): examples of Fig 4.3-4.20 -> results/tables/ch4_examples.md
REPRODUCE_TARGETS += reproduce-ch4
.PHONY: reproduce-ch4
reproduce-ch4: install
	$(PY) -m grasptool.reports.ch4_examples --corpus clouds $(call IF_QUICK,--repeat 1 --out results/ch4-quick,--out results)

# Thesis chapter 3 (PCA grasping): Table 3.1 (single view), Table 3.3 (two-camera final grasp and
# force balance) and Table 3.4 (two-camera computing time)
REPRODUCE_TARGETS += reproduce-table-3.1 reproduce-table-3.3 reproduce-table-3.4
.PHONY: reproduce-table-3.1 reproduce-table-3.3 reproduce-table-3.4
reproduce-table-3.1: install
	$(PY) -m grasptool.reports.table_3_1 --corpus clouds --out $(TABLES) $(call IF_QUICK,--repeat 1)
reproduce-table-3.3: install
	$(PY) -m grasptool.reports.table_3_3 --corpus clouds --out $(TABLES)
reproduce-table-3.4: install
	$(PY) -m grasptool.reports.table_3_4 --corpus clouds --out $(TABLES) $(call IF_QUICK,--repeat 1)

# Thesis chapter 6 (C-shape grasping): Table 6.5 (computing time, nine objects)
REPRODUCE_TARGETS += reproduce-table-6.5
.PHONY: reproduce-table-6.5
reproduce-table-6.5: install
	$(PY) -m grasptool.reports.table_6_5 --out $(TABLES) $(call IF_QUICK,--trials 2)

# Real-sensor analogues of Tables 3.2 (pca) and 6.6 (cshape) on the public real clouds of
# clouds/real/ (PCL test scenes, GPD's spray can, labelled mOSD learn objects): about 4 min on
# 2 cores; QUICK=1: the 5 PCL and GPD objects, 2 trials.
REPRODUCE_TARGETS += reproduce-real-experiments
.PHONY: reproduce-real-experiments
reproduce-real-experiments: install
	$(PY) -m grasptool.reports.real_experiments --clouds clouds/real --out $(TABLES) $(call IF_QUICK,--quick)

# Planner studies of thesis ch. 6, AIM 2017 and ICAR 2017 (OMPL logs, CSV, tables, plots).
# Full length takes hours (docs/planning.md) and resumes where it stopped; QUICK=1 runs
# 2 runs per planner of at most 1 s, afresh, into results/planners-quick/ (the committed
# results/<study>-quick/ snapshots are left as they are).
REPRODUCE_TARGETS += reproduce-planners
PLANNER_STUDIES ?= thesis-ch6 aim2017 icar2017
.PHONY: reproduce-planners
reproduce-planners: install
	@for s in $(PLANNER_STUDIES); do \
	  out=results/$(call IF_QUICK,planners-quick/$$s,$$s); \
	  $(GT) benchmark-planners configs/benchmarks/$$s.yaml -o $$out \
	    $(if $(filter 1,$(QUICK)),--quick --jobs $(JOBS),--resume) || exit 1; \
	done

# Grasp success in pybullet (what the thesis could not measure), every algorithm + the random
# antipodal baseline, 10 seeded poses per object; about 15 min on 2 cores, QUICK=1: 3 objects, 2 poses,
# top 1, 5 s hold.
REPRODUCE_TARGETS += reproduce-eval
.PHONY: reproduce-eval
reproduce-eval: install
	$(GT) evaluate --algorithm $(EVAL_ALGORITHMS) --corpus clouds --jobs $(JOBS) \
	  $(if $(filter 1,$(QUICK)),--quick -o results/eval-quick,--poses 10 --top 3 -o results/eval)

EVAL_ALGORITHMS := cshape,cshape-best,cshape-gravity,pca,boundary,concavity

# The same evaluation on poses 10-19, which no choice of the simulation or of a ranking was made
# on: a held-out check of results/eval (about 15 min on 2 cores; QUICK=1: --quick).
REPRODUCE_TARGETS += reproduce-eval-heldout
.PHONY: reproduce-eval-heldout
reproduce-eval-heldout: install
	$(GT) evaluate --algorithm $(EVAL_ALGORITHMS) --corpus clouds --jobs $(JOBS) \
	  --first-pose 10 $(call IF_QUICK,--quick -o results/eval-heldout-quick,--poses 10 --top 3 -o results/eval-heldout)

# The learned C-shape order (rank learned, the cshape-learned row): execute the 15 most central
# C-shape candidates of every pose 0-19 of the objects that fit the gripper (about 20 min on
# 2 cores), train the logistic model on them -> configs/models/cshape_ranker.json, and check it
# leave-one-object-out -> results/ranker/ (trials.csv, loo.md). Poses 20-29 (reproduce-eval-fresh)
# are never trained on.
QUICK_FIT_OBJECTS := electric_drill,golden_box,golden_cylinder
FIT_OBJECTS := electric_drill,golden_box,golden_cylinder,golden_sphere,kinect,milk_carton,mug,shampoo_bottle,spray_bottle,teddy_bear,telephone_handset,u_part,vase,water_bottle,wine_glass
.PHONY: train-cshape-ranker
train-cshape-ranker: install
	$(GT) evaluate --algorithm cshape-gravity --no-baseline --objects $(FIT_OBJECTS) --poses 20 --top 15 \
	  --jobs $(JOBS) -o results/ranker/collect
	$(PY) -m grasptool.sim.ranker_training results/ranker/collect/results.json \
	  --model configs/models/cshape_ranker.json --report results/ranker

# Every algorithm with the learned order beside it, on poses 20-29: neither the simulation, nor a
# ranking, nor the learned model was chosen or trained on them (about 17 min on 2 cores; QUICK=1: --quick).
REPRODUCE_TARGETS += reproduce-eval-fresh
.PHONY: reproduce-eval-fresh
reproduce-eval-fresh: install
	$(GT) evaluate --algorithm $(EVAL_ALGORITHMS),cshape-learned --corpus clouds --jobs $(JOBS) \
	  --first-pose 20 $(call IF_QUICK,--quick -o results/eval-fresh-quick,--poses 10 --top 3 -o results/eval-fresh)

# A second test set for the learned order: poses 30-39 of the objects that fit the gripper, top 1,
# beside the gravity order and the baseline (about 4 min on 2 cores; QUICK=1: --quick, 3 objects).
REPRODUCE_TARGETS += reproduce-eval-poses30
.PHONY: reproduce-eval-poses30
reproduce-eval-poses30: install
	$(GT) evaluate --algorithm cshape-learned,cshape-gravity --objects $(call IF_QUICK,$(QUICK_FIT_OBJECTS),$(FIT_OBJECTS)) \
	  --corpus clouds --jobs $(JOBS) --first-pose 30 $(call IF_QUICK,--quick -o results/eval-poses30-quick,--poses 10 --top 1 -o results/eval-poses30)

# How much those success rates depend on the simulation's assumptions: evaluate once per variant of
# configs/eval/sensitivity.yaml (object mass, friction, torsional friction, finger pads, positioning
# error) -> results/eval-sensitivity/sensitivity.md; resumes variants already run; QUICK=1: --quick.
REPRODUCE_TARGETS += reproduce-eval-sensitivity
.PHONY: reproduce-eval-sensitivity
reproduce-eval-sensitivity: install
	$(PY) -m grasptool.reports.eval_sensitivity --config configs/eval/sensitivity.yaml --jobs $(JOBS) \
	  $(if $(filter 1,$(QUICK)),--quick -o results/eval-sensitivity-quick,-o results/eval-sensitivity)

# The same question for the learned order, on its test poses 20-29 (configs/eval/sensitivity-learned.yaml,
# about 20 min on 2 cores) -> results/eval-sensitivity-learned/sensitivity.md.
REPRODUCE_TARGETS += reproduce-eval-sensitivity-learned
.PHONY: reproduce-eval-sensitivity-learned
reproduce-eval-sensitivity-learned: install
	$(PY) -m grasptool.reports.eval_sensitivity --config configs/eval/sensitivity-learned.yaml --jobs $(JOBS) \
	  $(if $(filter 1,$(QUICK)),--quick -o results/eval-sensitivity-learned-quick,-o results/eval-sensitivity-learned)

REPRODUCE_TARGETS ?=

# One picture per corpus object and algorithm, and trajectory strips (a handful with QUICK=1).
.PHONY: reproduce-pictures
reproduce-pictures: install
	$(PY) -m grasptool.reports.pictures --corpus clouds $(call IF_QUICK,--quick --out results/pictures-quick,--out results/pictures)

# Every reproduce-* rule of this Makefile, listed in REPRODUCE_TARGETS or not; pictures last.
REPRODUCE_FOUND = $(shell sed -n 's/^\(reproduce-[A-Za-z0-9._-]*\):.*/\1/p' $(firstword $(MAKEFILE_LIST)))
REPRODUCE_ALL = $(filter-out reproduce-pictures,$(REPRODUCE_TARGETS) $(filter-out $(REPRODUCE_TARGETS),$(REPRODUCE_FOUND))) reproduce-pictures
export QUICK

# `make reproduce [QUICK=1]` runs every reproduction (QUICK passed down; each target decides what
# quick means), logs time, exit code, quick mode (its commands differ with QUICK=1) and load per
# target in results/reproduce_runs.tsv, then writes one browsable report. A failing target is
# recorded and the others still run; the exit status says whether all passed.
reproduce: install
	@$(if $(findstring n,$(firstword -$(MAKEFLAGS))),echo "make reproduce would run: $(REPRODUCE_ALL)"; exit 0;) \
	mkdir -p results; printf 'target\tseconds\texit\tquick\tload\n' > results/reproduce_runs.tsv; fail=0; \
	dry=$$(mktemp -d); \
	for t in $(REPRODUCE_ALL); do \
	  $(MAKE) -s -n $$t QUICK=1 > $$dry/1 2>&1; $(MAKE) -s -n $$t QUICK=0 > $$dry/0 2>&1; \
	  if cmp -s $$dry/0 $$dry/1; then q=no; else q=yes; fi; \
	  echo "== $$t (QUICK=$(QUICK))"; s=$$(date +%s.%N); \
	  $(MAKE) --no-print-directory $$t QUICK=$(QUICK); rc=$$?; \
	  e=$$(date +%s.%N); load=$$(cut -d' ' -f1 /proc/loadavg); \
	  printf '%s\t%s\t%s\t%s\t%s\n' $$t $$(awk "BEGIN{printf \"%.1f\", $$e - $$s}") $$rc $$q $$load >> results/reproduce_runs.tsv; \
	  [ $$rc -eq 0 ] || fail=1; \
	done; rm -rf $$dry; \
	$(PY) -m grasptool.reports.report --results results --out results/report/index.html $(call IF_QUICK,--quick); \
	column -t -s "$$(printf '\t')" results/reproduce_runs.tsv 2>/dev/null || cat results/reproduce_runs.tsv; \
	exit $$fail

# Public development objects: pybullet_data random_urdfs 000-099 (even = train, odd = test;
# 500-999 are held out and refused) -> clouds/public/random_urdfs/{train,test}/
.PHONY: clouds-public
clouds-public: install
	$(PY) -m grasptool.corpus.public --out clouds/public/random_urdfs --first 0 --count 100

# Fidelity tables of the planner studies (results/<study>*/fidelity.md) from their committed
# runs.csv: Spearman rho of time, solved % and length against the papers, reasons per planner.
.PHONY: fidelity-planners
fidelity-planners: install
	@for d in results/thesis-ch6 results/thesis-ch6-* results/aim2017* results/icar2017*; do \
	  [ -f $$d/runs.csv ] || continue; s=$$(basename $$d | sed -E 's/-(quick|runs3|moveit)$$//'); \
	  $(PY) -m grasptool.planning.fidelity $$s $$d || exit 1; \
	done

# Grasp success on public objects nobody here designed (pybullet_data random_urdfs 000-099,
# clouds/public/random_urdfs; even numbers train, odd test): every algorithm, auto and the random
# baseline, 3 poses, top 1 -> results/eval-public/{train,test}/ and summary.md.
# QUICK=1: --quick (3 objects, 2 poses, 5 s hold) -> results/eval-public-quick/.
EVAL_PUBLIC_ALGORITHMS := cshape,cshape-best,cshape-learned,pca,pca-move,boundary,boundary-top,auto
EVAL_PUBLIC_OUT = $(if $(filter 1,$(QUICK)),results/eval-public-quick,results/eval-public)
EVAL_PUBLIC_RUN = $(if $(filter 1,$(QUICK)),--quick,--poses 3 --top 1)
REPRODUCE_TARGETS += reproduce-eval-public
.PHONY: reproduce-eval-public
reproduce-eval-public: install
	$(GT) evaluate --algorithm $(EVAL_PUBLIC_ALGORITHMS) --corpus clouds/public/random_urdfs/train \
	  --jobs $(JOBS) $(EVAL_PUBLIC_RUN) -o $(EVAL_PUBLIC_OUT)/train
	$(GT) evaluate --algorithm $(EVAL_PUBLIC_ALGORITHMS) --corpus clouds/public/random_urdfs/test \
	  --jobs $(JOBS) $(EVAL_PUBLIC_RUN) -o $(EVAL_PUBLIC_OUT)/test
	$(PY) -m grasptool.sim.eval_public --train $(EVAL_PUBLIC_OUT)/train --test $(EVAL_PUBLIC_OUT)/test \
	  -o $(EVAL_PUBLIC_OUT)

# auto's calibration (configs/models/auto_calibration.json) from its members' rows on the train part
# of results/eval-public (never the test part); leave-one-object-out in auto_calibration.md there.
.PHONY: train-auto-calibration
train-auto-calibration: install
	$(PY) -m grasptool.sim.auto_training results/eval-public/train/results.json \
	  --model configs/models/auto_calibration.json --report results/eval-public/auto_calibration.md

# Mutation fuzzing of every reader and config YAML (tests/fuzzing.py): FUZZ_N cases per format,
# summary in results/fuzz/summary.json; exit 1 on any crash, hang or bad message.
FUZZ_N ?= 10000
.PHONY: fuzz
fuzz: install
	$(PY) tests/fuzzing.py --per-format $(FUZZ_N) --out results/fuzz/summary.json --save results/fuzz/cases
