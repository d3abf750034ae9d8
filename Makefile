# servosize: two commands on a fresh Debian 12 machine with Python 3.11:
#   make demo   -- install into .venv and size the bundled example workbooks into out/
#   make test   -- install into .venv and run the whole test suite
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Debian packages: WeasyPrint's Pango stack, LibreOffice (headless) and poppler for the real-client tests.
APT_PACKAGES := libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz-subset0 fonts-dejavu-core \
                libreoffice-calc-nogui poppler-utils

.PHONY: demo test lint bench system venv clean

system:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO="sudo"; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

demo: system venv
	$(VENV)/bin/servosize demo --out out

test: system venv
	$(VENV)/bin/ruff check engine tests bench
	$(VENV)/bin/ruff format --check engine tests bench
	# Bytecode written even where the environment says PYTHONDONTWRITEBYTECODE: the suite starts many
	# servosize processes and 2 xdist workers, each compiling the engine and re-writing the tests'
	# asserts again without it (clean clone, idle 2-core box: 5:35 -> 4:58, issue 17).
	env -u PYTHONDONTWRITEBYTECODE $(PY) -m pytest -q

lint: venv
	$(VENV)/bin/ruff check engine tests bench
	$(VENV)/bin/ruff format --check engine tests bench

# Not part of `make test`: several minutes. BENCH_ARGS="--only sweep,batch" or "--quick" to narrow it.
bench: venv
	$(PY) bench/make_results.py $(BENCH_ARGS)

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
