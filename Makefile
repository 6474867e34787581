# Variables are the interface: make meshes SCAD=path/to/assembly.scad OUT=dir
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

SCAD ?= scad/sm465_assembled.scad
PROBLEM ?= problems/sm465.toml
SEED ?= 1
# TIME_LIMIT, SCENE: empty means the problem's own (the problem file's or the cfg's
# time limit; plan.json's scene)
TIME_LIMIT ?=
PLANNER ?= rrtconnect
N ?= 20
SCENE ?=
MOVING ?=
PATH_FILE ?= $(or $(OUT),out)/path.csv
# make bench: 30 s per run unless TIME_LIMIT is given (the planners that fail use all of
# it, 7 rows x 20 seeds); BENCH_PLANNERS: a comma-separated subset (default: all but
# ours-parallel).
BENCH_TIME_LIMIT ?= $(if $(filter command line environment,$(origin TIME_LIMIT)),$(TIME_LIMIT),30)
BENCH_PLANNERS ?=

# Keep caches inside the tree so nothing writes to the home folder.
export XDG_CACHE_HOME := $(CURDIR)/.cache
export MPLCONFIGDIR := $(CURDIR)/.cache/matplotlib
export OPENSCAD_PARSER_CACHE_DIR := $(CURDIR)/.cache/openscad_parser
export VTK_DEFAULT_OPENGL_WINDOW ?= vtkEGLRenderWindow

.PHONY: setup meshes plan render verify bench bench-meshes bench-collision bench-trajectory \
	ompl-cpp bench-ompl-cpp native bench-native \
	bench-suite fuzz docs test lint clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	bash scripts/system_deps.sh
	touch $@

setup: $(STAMP)

# The discrete checks and the certificate's sweep in native code (geometry/collision/cpp/)
# in build/native/: built when g++, Python's headers, Eigen and libfcl-dev are there
# (scripts/system_deps.sh installs them; coal's headers come with its wheel); without
# them one line says so and the planner runs its Python checks (the same poses, verdicts
# and paths, slower)
native: $(STAMP)
	$(PY) -m geometry.collision.native_build

meshes: $(STAMP)
	$(PY) -m scripts.make_meshes --scad $(SCAD) --out $(or $(OUT),build)

# An OMPL.app cfg (PROBLEM=../shared/benchmarks/omplapp/cubicles.cfg) needs no meshes built
plan: $(STAMP) native
	$(if $(filter %.cfg,$(PROBLEM)),,$(PY) -m scripts.make_meshes --scad $(SCAD) --out build)
	$(PY) -m scripts.plan --problem $(PROBLEM) --seed $(SEED) \
		$(if $(TIME_LIMIT),--time-limit $(TIME_LIMIT)) --planner $(PLANNER) --out $(or $(OUT),out)

render: $(STAMP)
	$(PY) -m scripts.render --out $(or $(OUT),out)

verify: $(STAMP)
	$(PY) -m scripts.verify $(PATH_FILE) $(if $(SCENE),--scene $(SCENE)) \
		$(if $(MOVING),--moving $(MOVING)) $(if $(CLEARANCE),--clearance-mm $(CLEARANCE))

bench: $(STAMP) native
	$(PY) -m pip install -q -e '.[dev,bench]'
	$(PY) -m scripts.make_meshes --scad $(SCAD) --out build
	$(PY) -m benchmarks.race --n $(N) --time-limit $(BENCH_TIME_LIMIT) --out $(or $(OUT),bench) \
		$(if $(BENCH_PLANNERS),--planners $(BENCH_PLANNERS))

bench-meshes: $(STAMP)
	$(PY) -m benchmarks.meshes

bench-collision: $(STAMP) native
	$(PY) -m scripts.make_meshes --scad $(SCAD) --out build
	$(PY) -m benchmarks.collision

# The smooth trajectory against rest-to-rest on seeds 1-N (bench/trajectory.md); BASE=dir
# (a source tree, e.g. from git worktree add) also times the smoothing against its code
bench-trajectory: $(STAMP)
	$(PY) -m scripts.make_meshes --scad $(SCAD) --out build
	$(PY) -m benchmarks.trajectory --seeds 1-$(N) --problem $(PROBLEM) --out $(or $(OUT),bench) \
		$(if $(BASE),--compare-with $(BASE))

# The native checks against the Python checks, the same seeds side by side in one process
# (bench/native/summary.md); PROBLEMS: OMPL.app names of SUITE and/or sm465
bench-native: $(STAMP) native
	$(PY) -m benchmarks.native --seeds 1-$(N) --omplapp $(SUITE) \
		$(if $(PROBLEMS),--problems $(PROBLEMS)) --out $(or $(OUT),bench/native)

# The C++ OMPL runner (Debian libompl-dev, libfcl-dev, libassimp-dev) in build/ompl_cpp/
ompl-cpp: $(STAMP)
	$(PY) -m benchmarks.ompl_build

# The runner on every OMPL.app problem of SUITE, paths re-certified (bench/omplapp_cpp/)
SUITE ?= ../shared/benchmarks/omplapp
SEEDS ?= 1,2,3
CAP ?= 30
bench-ompl-cpp: ompl-cpp
	$(PY) -m benchmarks.measure_cpp --suite $(SUITE) --seeds $(SEEDS) --cap $(CAP) \
		$(if $(PLANNERS),--planners $(PLANNERS)) --out $(or $(OUT),bench/omplapp_cpp)

# make fuzz [KIND=scad] [N=10000] [SEED=1]: KIND is scad, problem, scene, path, trajectory,
# plan or render (benchmarks/fuzz); the table goes to bench/fuzz (scad) or bench/fuzz/KIND.
# N is the bench's variable too, so its default here is 10000 unless N is given on the
# command line or in the environment.
FUZZ_N := $(if $(filter command line environment,$(origin N)),$(N),10000)

fuzz: $(STAMP)
	nice -n 10 $(PY) -m benchmarks.fuzz --kind $(or $(KIND),scad) --n $(FUZZ_N) --seed $(SEED) \
		--out $(or $(OUT),bench/fuzz$(if $(filter-out scad,$(KIND)),/$(KIND)))

# The suite benchmark (bench/suite/): every problem of SUITE, ours against OMPL with a Python
# checker and in C++, paths re-certified, runs as Dask tasks (SCHEDULER=tcp://host:8786 for a
# running cluster, serial for none). TIME_LIMIT replaces each cfg's limit, MAX_TIME caps it.
bench-suite: $(STAMP) native
	$(PY) -m benchmarks.suite --suite $(SUITE) --n $(N) --out $(or $(OUT),bench/suite) \
		$(if $(PLANNERS),--planners $(PLANNERS)) $(if $(PROBLEMS),--problems $(PROBLEMS)) \
		$(if $(filter command line environment,$(origin TIME_LIMIT)),--time-limit $(TIME_LIMIT)) \
		$(if $(MAX_TIME),--max-time $(MAX_TIME)) $(if $(SCHEDULER),--scheduler $(SCHEDULER)) \
		$(if $(WORKERS),--workers $(WORKERS)) $(if $(FRESH),--fresh)

docs: $(STAMP)
	$(PY) -m scripts.make_docs

test: $(STAMP) native
	$(PY) -m pytest -q

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

clean:
	rm -rf build out bench .cache .pytest_cache .ruff_cache
