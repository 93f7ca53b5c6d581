# bvhrender: `make demo` installs and renders a sample; `make test` runs the tests.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
SAMPLE := fixtures/bvhtoolbox_walk01_sci_e007.bvh

.PHONY: install test demo bench clean

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	tools/system-deps
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

test: install
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

demo: install
	mkdir -p out
	$(BIN)/bvhrender info $(SAMPLE)
	$(BIN)/bvhrender $(SAMPLE) -o out/demo.mp4
	$(BIN)/bvhrender $(SAMPLE) -o out/demo.gif --size 480x360 --label
	@echo "open out/demo.mp4 or out/demo.gif"

bench: install
	$(BIN)/python -m pip install --quiet matplotlib
	$(BIN)/python bench/bench_parse.py
	$(BIN)/python bench/bench_kinematics.py
	$(BIN)/python bench/bench_encode.py
	$(BIN)/python bench/bench_render.py
	$(BIN)/python bench/bench_batch.py
	$(BIN)/python bench/bench_arrays.py
	$(BIN)/python bench/bench_gallery.py

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis build *.egg-info
