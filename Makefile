# Carina: the two commands of the README are `make trial` and `make test`.
# Everything they need is installed from here (cargo fetches crates; Python tools go in .venv).

CARGO ?= cargo
VENV  ?= .venv
PY    := $(VENV)/bin/python
SCENE ?= scenes/model_1.toml

.PHONY: test trial lint venv oracle bench help

help:
	@echo "make trial   - run the main job on $(SCENE)"
	@echo "make test    - run the whole test suite (what CI runs)"
	@echo "make lint    - rustfmt + clippy -D warnings"
	@echo "make bench   - criterion benchmarks"

test:
	$(CARGO) test --workspace
	$(MAKE) oracle

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

# Python tools used only as independent oracles and baselines (never by the binary).
$(PY):
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt

venv: $(PY)

oracle: $(PY)
	@echo "oracle tests: none yet"

bench:
	$(CARGO) bench --workspace
