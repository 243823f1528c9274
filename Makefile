# Carina: the two commands of the README are `make trial` and `make test`.
# Everything they need is installed from here (cargo fetches crates; Python tools go in .venv).

CARGO ?= cargo
VENV  ?= .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SCENE ?= scenes/model_1.toml

.PHONY: test trial trials lint venv oracle bench fit-study models segmenter train-env help screenshot e2e

help:
	@echo "make trial   - run the main job on $(SCENE)"
	@echo "make test    - run the whole test suite (what CI runs)"
	@echo "make lint    - rustfmt + clippy -D warnings"
	@echo "make bench   - criterion benchmarks"
	@echo "make screenshot - a trial's recording in the rerun web viewer, screenshotted (needs chromium)"
	@echo "make e2e     - the web console in headless chromium (Playwright): supervise, draw, stop"
	@echo "make train-env - the torch training environment (.venv-train); make segmenter - retrain the box-prompted segmenter"

# The main job: the six-cut resection workflow on the simulated cell (see README).
trial: $(STAMP)
	$(CARGO) run --release -p carina -- trial $(SCENE) --captures

# The same on all five shipped models.
trials: $(STAMP)
	for s in scenes/model_*.toml; do $(CARGO) run --release -q -p carina -- trial $$s || exit 1; done

fit-study:
	$(CARGO) run --release -q -p carina -- fit-study datasets/trachea_clouds

# ONNX Runtime comes from the onnxruntime wheel in $(VENV); its path is exported so that the
# perception tests (and anything else using carina-perception) load that exact file.
ORT_DYLIB = $$(ls $(CURDIR)/$(VENV)/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so* | head -n 1)

test: $(STAMP)
	export CARINA_ORT_DYLIB="$(ORT_DYLIB)" && $(CARGO) test --workspace
	$(MAKE) oracle

# A two-cut trial's recording opened in the rerun web viewer in headless Chromium (Debian's
# `chromium`; .ci/run installs it), screenshotted and checked (robots drawn, not an empty
# viewer). It reuses the binary `make test` built (the test profile) rather than compiling a
# release build too.
SHOT_DIR := target/screenshot
CARINA_TEST_BIN := target/debug/carina
screenshot: $(STAMP)
	$(CARGO) test --workspace --no-run -q
	rm -rf $(SHOT_DIR)
	$(CARINA_TEST_BIN) trial $(SCENE) --perception truth --cuts 2 --out $(SHOT_DIR)/trial
	crates/carina-viz/scripts/screenshot.sh $(SHOT_DIR)/trial/recording.rrd $(SHOT_DIR)/viewer.png 30
	$(PY) crates/carina-viz/scripts/check_screenshot.py $(SHOT_DIR)/viewer.png

# In the test profile: the build scripts and proc macros `make test` compiled are reused (the
# dev profile would compile them again, with its own settings).
lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --profile test -- -D warnings

# The project venv: ONNX Runtime (the onnxruntime wheel, loaded by the binary), onnx (training
# export) and the Python tools used only as independent oracles and baselines.
$(STAMP): requirements-dev.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP)

# Regenerates the training data (seeds 11 and 12; the test set datasets/synthetic_small is seed
# 2026) and retrains/exports models/*.onnx with numpy (see models/README.md).
TRAIN_DATA := target/train_data
models: $(STAMP)
	rm -rf $(TRAIN_DATA)/train_s11 $(TRAIN_DATA)/val_s12
	$(CARGO) run --release -q -p carina -- dataset generate --scenes 160 --seed 11 --resolution 4x4 --out $(TRAIN_DATA)/train_s11
	$(CARGO) run --release -q -p carina -- dataset generate --scenes 24 --seed 12 --resolution 4x4 --out $(TRAIN_DATA)/val_s12
	cd training && $(CURDIR)/$(PY) -u train.py --train $(CURDIR)/$(TRAIN_DATA)/train_s11 \
	  --val $(CURDIR)/$(TRAIN_DATA)/val_s12 --test $(CURDIR)/datasets/synthetic_small \
	  --out $(CURDIR)/models --cache $(CURDIR)/$(TRAIN_DATA)/cache

# The training environment: torch (requirements-train.txt) in its own venv, used only by
# `make segmenter`. `make test` and `make trial` never need it.
TRAIN_VENV := .venv-train
TRAIN_PY   := $(TRAIN_VENV)/bin/python
TRAIN_STAMP := $(TRAIN_VENV)/.installed
$(TRAIN_STAMP): requirements-train.txt
	test -x $(TRAIN_PY) || python3 -m venv $(TRAIN_VENV)
	$(TRAIN_PY) -m pip install --quiet --disable-pip-version-check -r requirements-train.txt
	touch $(TRAIN_STAMP)

train-env: $(TRAIN_STAMP)

# Regenerates the box-prompted segmenter's data (trial-like: 2 x 2 renders, the camera
# 0.45-0.70 m above the target; seeds 31 train, 32 validation, 33 test), trains it with torch
# (seed 17), exports models/carina_prompt_seg.onnx and writes its card models/prompt_seg_card.json
# (steps, seeds, data hashes, IoU on every set). About 4 min of data and 8 min of training on
# 2 cores.
segmenter: train-env
	rm -rf $(TRAIN_DATA)/train_s31 $(TRAIN_DATA)/val_s32 $(TRAIN_DATA)/test_s33
	$(CARGO) run --release -q -p carina -- dataset generate --scenes 800 --seed 31 --resolution 2x2 --distance-m trial --out $(TRAIN_DATA)/train_s31
	$(CARGO) run --release -q -p carina -- dataset generate --scenes 120 --seed 32 --resolution 2x2 --distance-m trial --out $(TRAIN_DATA)/val_s32
	$(CARGO) run --release -q -p carina -- dataset generate --scenes 60 --seed 33 --resolution 2x2 --distance-m trial --out $(TRAIN_DATA)/test_s33
	cd training && $(CURDIR)/$(TRAIN_PY) -u segmenter.py --train $(CURDIR)/$(TRAIN_DATA)/train_s31 \
	  --val $(CURDIR)/$(TRAIN_DATA)/val_s32 --test $(CURDIR)/$(TRAIN_DATA)/test_s33 \
	  --test $(CURDIR)/datasets/synthetic_small --steps 2000 --out $(CURDIR)/models \
	  --cache $(CURDIR)/$(TRAIN_DATA)/cache

# Independent oracles: each compares our code with a third-party implementation. They build in
# the test profile, with the workspace's features, so that after `make test` nothing recompiles
# but the example itself.
oracle: $(STAMP)
	@mkdir -p target/oracle
	@for arm in ur10e ur5; do \
	  $(CARGO) run --profile test -q -p carina-kinematics --example ik_dump -- $$arm 2000 > target/oracle/$$arm.txt && \
	  $(PY) crates/carina-kinematics/tests/oracle_ur_analytic_ik.py $$arm target/oracle/$$arm.txt || exit 1; \
	done
	$(CARGO) test --workspace -q --test ur_rtde_oracle -- --ignored

bench: $(STAMP)
	$(CARGO) bench --workspace

# Long fuzz run of every reader of outside data (crates/carina-fuzz; see fuzz/README.md):
# FUZZ_SECONDS per target (default 600), one test thread, nice 19, seed FUZZ_SEED (default 1;
# give another to explore elsewhere: the seed is printed and logged, so any run can be
# repeated); figures are appended to fuzz/stats.log, failing inputs saved in fuzz/crashes/,
# and each target's kept corpus rewritten in fuzz/corpus/<target>/ (at most 100 inputs of 4 KiB).
# `make test` runs the brief pass: 1000 mutated inputs per target (CARINA_FUZZ_MUTATIONS), the same run on every machine.
FUZZ_SECONDS ?= 600
FUZZ_SEED ?= 1
.PHONY: fuzz
fuzz:
	CARINA_FUZZ_SECONDS=$(FUZZ_SECONDS) CARINA_FUZZ_SEED=$(FUZZ_SEED) CARINA_FUZZ_SAVE_CORPUS=1 \
	  CARINA_FUZZ_STATS=$(CURDIR)/fuzz/stats.log \
	  nice -n 19 $(CARGO) test --release -q -p carina-fuzz --test fuzz -- --test-threads=1 --nocapture

# The web console in a real browser: headless Chromium (Debian's; .ci/run installs it) driven
# by Playwright for Python (requirements-e2e.txt, into the project venv). A two-cut trial
# supervised by pointer — reject, draw boxes, approve, STOP mid-cut — then its record checked,
# on the sim and on the UR backend against `carina rehearse`; screenshots of every screen in
# target/e2e/{sim,ur}/screens. It reuses the test build's binary.
E2E_STAMP := $(VENV)/.e2e-installed
CHROMIUM = $$(command -v chromium || command -v chromium-browser)
$(E2E_STAMP): requirements-e2e.txt $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-e2e.txt
	touch $(E2E_STAMP)

e2e: $(E2E_STAMP)
	$(CARGO) test --workspace --no-run -q
	rm -rf target/e2e
	$(PY) tests/e2e/console.py $(CARINA_TEST_BIN) target/e2e/sim --scene $(SCENE) --chromium "$(CHROMIUM)"
	$(PY) tests/e2e/console.py $(CURDIR)/$(CARINA_TEST_BIN) target/e2e/ur --rehearse $(SCENE) --chromium "$(CHROMIUM)"
