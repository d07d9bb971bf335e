# langboot: `make demo` runs the main job, `make test` runs the test suite.
# Both install what they need first (a virtual environment in .venv, and the
# Debian packages below when missing: this machine is Debian and we are root).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
APT_PACKAGES := espeak-ng graphviz chromium sox sphinxtrain sphinxbase-utils pocketsphinx libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libosmesa6 hyperfine postgresql
SHARED := ../shared/AffordancesAndSpeech/bayesian_net

.PHONY: demo test test-slow test-all bench lint docs fuzz system-deps install clean serve axe

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	$(MAKE) --no-print-directory axe
	touch $@

# axe-core (npm), for the page's accessibility checks in the browser tests: into
# .venv/node_modules, never committed (tests/service/test_page.py finds it there).
AXE := $(VENV)/node_modules/axe-core/axe.min.js
axe: $(AXE)

$(AXE):
	@command -v npm >/dev/null || { if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends npm >/dev/null; }
	npm install --prefix $(VENV) --no-save --no-audit --no-fund --loglevel=error 'axe-core@^4'
	test -f $@

system-deps:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi

demo: system-deps $(STAMP)
	$(BIN)/langboot demo

serve: system-deps $(STAMP)
	$(BIN)/langboot serve

# The suite (under 5 minutes on 2 cores): everything but the end-to-end checks marked slow.
# --doctest-modules src/langboot: the docstring examples run too (none is skipped).
test: system-deps $(STAMP) $(AXE)
	$(BIN)/python -m pytest -n 2 -q -rs -m "not slow" --doctest-modules src/langboot tests

# The end-to-end checks (a whole demo, a browser teaching a learner, a killed server, a real
# PostgreSQL server): .ci/run runs them after `make test`.
test-slow: system-deps $(STAMP) $(AXE)
	$(BIN)/python -m pytest -n 2 -q -rs -m slow tests

# Both in one run.
test-all: system-deps $(STAMP) $(AXE)
	$(BIN)/python -m pytest -n 2 -q -rs --doctest-modules src/langboot tests

bench: system-deps $(STAMP)
	$(BIN)/python benchmarks/run.py
	$(BIN)/python benchmarks/bench_staged.py
	$(BIN)/python benchmarks/bench_speech.py
	$(BIN)/python benchmarks/bench_physics.py
	$(BIN)/python benchmarks/bench_web.py
	$(BIN)/python benchmarks/bench_startup.py

# Fuzz every reader (hostile and careless files must give clear errors, never a crash): mutated files, BIF networks from a grammar, audio in
# every format libsndfile writes, the service's form fields: 9,200 Hypothesis cases for each
# of 11 readers (>= 100,000 in all), each under a memory cap (address space + 1 GiB) and
# 10 s; prints the cases, the slowest case and peak memory, and the crashes (any fails the run).
FUZZ_EXAMPLES ?= 9200
fuzz: $(STAMP)
	rm -f .fuzz-report.jsonl
	LANGBOOT_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) LANGBOOT_FUZZ_REPORT=$(CURDIR)/.fuzz-report.jsonl \
	  $(BIN)/python -m pytest -n 2 -q -p no:cacheprovider tests/fuzz; rc=$$?; \
	$(BIN)/python tests/fuzz/summary.py .fuzz-report.jsonl $$rc; exit $$rc

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports
	$(MAKE) docs

# The documentation site, into site/ (mkdocs.yml; strict: a broken link or a docstring
# warning fails). It builds offline. The two variables silence banners that plugins print.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build --strict --quiet

clean:
	rm -rf $(VENV) .pytest_cache build dist site
