# Carina: the two commands of the README are `make trial` and `make test`.
# Everything they need is installed from here (cargo fetches crates; Python tools go in .venv).

CARGO ?= cargo
VENV  ?= .venv
PY    := $(VENV)/bin/python
SCENE ?= scenes/model_1.toml

.PHONY: test trial trials lint venv oracle bench fit-study help

help:
	@echo "make trial   - run the main job on $(SCENE)"
	@echo "make test    - run the whole test suite (what CI runs)"
	@echo "make lint    - rustfmt + clippy -D warnings"
	@echo "make bench   - criterion benchmarks"

# The main job: a scripted six-cut resection on the simulated cell (see README).
trial:
	$(CARGO) run --release -p carina -- scripted $(SCENE) --captures

# The same on all five shipped models.
trials:
	for s in scenes/model_*.toml; do $(CARGO) run --release -q -p carina -- scripted $$s || exit 1; done

fit-study:
	$(CARGO) run --release -q -p carina -- fit-study datasets/trachea_clouds

test:
	$(CARGO) test --workspace
	$(MAKE) oracle

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

# Python tools used only as independent oracles and baselines (never by the binary).
STAMP := $(VENV)/.installed

$(STAMP): requirements-dev.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP)

# Independent oracles: each compares our code with a third-party implementation.
oracle: $(STAMP)
	@mkdir -p target/oracle
	@for arm in ur10e ur5; do \
	  $(CARGO) run -q -p carina-kinematics --example ik_dump -- $$arm 2000 > target/oracle/$$arm.txt && \
	  $(PY) crates/carina-kinematics/tests/oracle_ur_analytic_ik.py $$arm target/oracle/$$arm.txt || exit 1; \
	done
	$(CARGO) test -q -p carina-ur --test ur_rtde_oracle -- --ignored

bench: $(STAMP)
	$(CARGO) bench --workspace
