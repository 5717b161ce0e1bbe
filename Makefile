# coordtool: `make demo` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT := out

.PHONY: demo test lint bench results browser clean fuzz

KERNELS := $(wildcard coordtool/kernels/*.pyx coordtool/kernels/*.pxd coordtool/kernels/*.hpp) setup.py

# the compiled kernels are built by the install: a changed .pyx, .pxd, .hpp or setup.py reinstalls
$(STAMP): pyproject.toml $(KERNELS)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

# Debian's Chromium and ChromeDriver drive the HTML report test in a real browser.
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null)

demo: $(STAMP)
	$(VENV)/bin/coordtool simulate --scenario straight-line --out $(OUT)/straight-line
	$(VENV)/bin/coordtool simulate --scenario spaceball --out $(OUT)/spaceball
	$(VENV)/bin/coordtool replay sample_logs/spaceball.mcap --out $(OUT)/replay
	$(VENV)/bin/coordtool report $(OUT)/straight-line $(OUT)/spaceball $(OUT)/replay --html $(OUT)/report.html
	@echo "report: $(abspath $(OUT)/report.html)"

test: $(STAMP) browser
	$(PY) -m pytest

lint: $(STAMP)
	$(VENV)/bin/ruff check coordtool tests
	$(VENV)/bin/ruff format --check coordtool tests
	$(VENV)/bin/mypy

# a big seeded corpus of bad inputs through the CLI (tests/reliability/corpus.py); the
# test suite runs a small one
fuzz: $(STAMP)
	$(PY) -m tests.reliability.corpus --size 1500 --seed 15

# the Robotics Toolbox (the bench extra) in a venv of its own: in .venv its packages would
# change the other figures (docs/bench.md)
RTB_VENV := .venv-rtb
$(RTB_VENV)/.installed: pyproject.toml
	test -x $(RTB_VENV)/bin/python || $(PYTHON) -m venv $(RTB_VENV)
	$(PYTHON) -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['bench']))" > $(RTB_VENV)/requirements.txt
	$(RTB_VENV)/bin/python -m pip install -q -r $(RTB_VENV)/requirements.txt
	touch $@

bench: $(STAMP) $(RTB_VENV)/.installed
	$(PY) -m coordtool.bench --out bench.json --rtb-python $(RTB_VENV)/bin/python

results: $(STAMP)
	$(PY) -m coordtool.bench.results --out docs/results.md

clean:
	rm -rf $(OUT) bench.json .pytest_cache $(RTB_VENV)
