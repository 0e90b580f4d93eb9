# The two Quick-start commands (`make demo`, `make test`) set everything up themselves:
# a .venv with the pinned Python requirements and the `pbd` wheel built by maturin.
SHELL := /bin/bash
VENV := $(CURDIR)/.venv
PY := $(VENV)/bin/python
export VIRTUAL_ENV := $(VENV)
export PATH := $(VENV)/bin:$(PATH)
# One cargo profile (release) for tests, benches and the wheel: nothing is built twice.
CARGO_PROFILE := --release

.PHONY: demo test bench wheel wheel-check venv develop rust-test py-test lint clean fuzz fuzz-smoke

$(VENV)/.installed: requirements.txt sim/pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e sim
	touch $@

$(VENV)/.installed-bench: $(VENV)/.installed requirements-bench.txt
	$(PY) -m pip install --quiet -r requirements-bench.txt
	touch $@

venv: $(VENV)/.installed

# Build the pyo3 extension into the venv (incremental: cargo skips it when nothing changed).
develop: venv
	maturin develop --quiet $(CARGO_PROFILE) -m crates/py/Cargo.toml

# The main job on the embedded default scenario: the SS-DMP playback, learning from the
# embedded demonstrations and playing that skill, kinesthetic refinement of it by the simulated
# teacher and the refined skill assembling, the refined skill played autonomously (mode play)
# on randomised scenes, and the scripted assembly.
demo: develop
	cargo build --quiet $(CARGO_PROFILE) -p pbd-rt-ctrl -p pbd-learn
	$(PY) examples/demo.py
	target/release/pbd-learn demo --demos data/demos -o out/skill.json
	$(PY) examples/demo_skill.py
	$(PY) examples/demo_teach.py
	$(PY) examples/demo_play.py
	$(PY) examples/demo_assembly.py

# the wheel's type stubs against the installed wheel (mypy's stubtest) belong to the lint too
lint: develop
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets $(CARGO_PROFILE) -- -D warnings
	$(PY) -m mypy.stubtest pbd

rust-test: venv
	cargo test --workspace $(CARGO_PROFILE)

py-test: develop
	$(PY) -m pytest -q tests sim

test: lint rust-test py-test wheel-check fuzz-smoke

# The wheel as a user gets it: built, installed with plain pip into a fresh venv outside the
# repository, and the README's Python snippets run there with the repository hidden (nothing may
# need the source tree).
WHEEL_VENV := $(or $(TMPDIR),/tmp)/pbd-wheel-check
wheel-check: wheel
	rm -rf $(WHEEL_VENV) && python3 -m venv $(WHEEL_VENV)
	$(WHEEL_VENV)/bin/python -m pip install --quiet --force-reinstall dist/pbd_bimanual-*.whl
	# the type stubs and the PEP 561 marker ship in the wheel
	$(WHEEL_VENV)/bin/python -c "import pathlib, pbd; p = pathlib.Path(pbd.__file__).parent; missing = [f for f in ('py.typed', '_pbd.pyi', 'quat.pyi', 'dmp.pyi', 'dualarm.pyi', 'learn.pyi', 'log.pyi') if not (p / f).is_file()]; assert not missing, missing"
	cp README.md tests/snippets.py $(WHEEL_VENV)/
	# the repository (build tree included) is hidden under an empty tmpfs while the snippets run
	cd $(WHEEL_VENV) && if unshare -m --propagation private true 2>/dev/null; then \
		unshare -m --propagation private sh -c 'mount -t tmpfs none "$(CURDIR)" && test ! -e "$(CURDIR)/Makefile" && echo "wheel-check: $(CURDIR) hidden" && exec env -u VIRTUAL_ENV -u PYTHONPATH ./bin/python snippets.py README.md'; \
	else \
		echo "wheel-check: no mount namespace here, the build tree stays visible"; \
		env -u VIRTUAL_ENV -u PYTHONPATH ./bin/python snippets.py README.md; \
	fi

# Fuzzing (cargo-fuzz on the nightly toolchain, installed into .tools): every file format and the
# control-service request, fuzz/fuzz_targets/. New inputs go to out/fuzz/<target>; the seeds in
# fuzz/corpus/<target> are kept in the repository; a crash is written to fuzz/artifacts/<target>.
FUZZ_TARGETS := urdf demo skill dmp scenario control
TOOLS := $(CURDIR)/.tools
CARGO_FUZZ := cd fuzz && PATH=$(TOOLS)/bin:$$PATH cargo +nightly fuzz
FUZZ_RUNS ?= 100000

$(TOOLS)/bin/cargo-fuzz:
	cargo install --quiet --locked cargo-fuzz --version 0.13.2 --root $(TOOLS)

# at least FUZZ_RUNS executions of each target, 0 crashes (make fuzz FUZZ_RUNS=1000000 for more)
fuzz: $(TOOLS)/bin/cargo-fuzz
	$(CARGO_FUZZ) build -O
	set -o pipefail; for t in $(FUZZ_TARGETS); do mkdir -p out/fuzz/$$t; echo "fuzz $$t"; \
		($(CARGO_FUZZ) run -O $$t ../out/fuzz/$$t corpus/$$t -- -runs=$(FUZZ_RUNS) -print_final_stats=1 2>&1 \
			| grep -E 'stat::number_of_executed_units|SUMMARY|panicked|Done') || exit 1; done

# a few seconds of each target (make test)
fuzz-smoke: $(TOOLS)/bin/cargo-fuzz
	$(CARGO_FUZZ) build -O
	set -o pipefail; for t in $(FUZZ_TARGETS); do mkdir -p out/fuzz/$$t; echo "fuzz smoke $$t"; \
		($(CARGO_FUZZ) run -O $$t ../out/fuzz/$$t corpus/$$t -- -max_total_time=3 2>&1 | tail -1) || exit 1; done

bench: develop $(VENV)/.installed-bench
	cargo bench --workspace
	cargo build --quiet $(CARGO_PROFILE) -p pbd-rt-ctrl
	for script in bench/*.py; do $(PY) $$script || exit 1; done

wheel: venv
	rm -rf dist
	maturin build --quiet $(CARGO_PROFILE) -m crates/py/Cargo.toml --out dist

clean:
	cargo clean
	rm -rf $(VENV) out dist fuzz/target
