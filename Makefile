# Inbetween: `make run` opens the bundled demo, `make test` runs the whole suite.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
DEMO   := assets/ball.json
STAMP  := $(VENV)/.installed

.PHONY: run test lint format bench clean

# The Khronos glTF validator (npm) checks every exported file in the suite.
VALIDATOR := tests/app/interchange/node_modules/gltf-validator

# The stamp is remade whenever pyproject.toml changes, so both targets stay idempotent.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

# With a display: the editor on the demo. Without one: a headless render of it.
run: $(STAMP)
	@if [ -n "$$DISPLAY$$WAYLAND_DISPLAY" ]; then \
		$(VENV)/bin/inbetween edit $(DEMO); \
	else \
		echo "No display found: rendering $(DEMO) headless instead."; \
		$(VENV)/bin/inbetween render $(DEMO) --out out/demo --gif out/demo/ball.gif \
			--overlays paths,ticks && echo "Frames and GIF written to out/demo/"; \
	fi

$(VALIDATOR): tests/app/interchange/package.json tests/app/interchange/package-lock.json
	npm --prefix tests/app/interchange ci --no-audit --no-fund
	touch $(VALIDATOR)

# The official Spine runtime (spine-core) plays every exported skeleton in the suite.
SPINE_RUNTIME := tests/app/interchange/spine_runtime/node_modules/@esotericsoftware/spine-core
$(SPINE_RUNTIME): tests/app/interchange/spine_runtime/package.json \
		tests/app/interchange/spine_runtime/package-lock.json
	npm --prefix tests/app/interchange/spine_runtime ci --no-audit --no-fund
	touch $(SPINE_RUNTIME)

test: $(STAMP) $(VALIDATOR) $(SPINE_RUNTIME)
	$(PY) -m pytest -n 2

lint: $(STAMP)
	$(VENV)/bin/ruff check .

format: $(STAMP)
	$(VENV)/bin/ruff format .

bench: $(STAMP)
	for b in bench/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) build dist *.egg-info out .pytest_cache .ruff_cache tests/app/interchange/node_modules \
		tests/app/interchange/spine_runtime/node_modules
