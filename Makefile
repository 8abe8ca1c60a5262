# `make demo` and `make test` each set up what is missing (Debian packages, .venv, the package).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.relief-installed
# naga as WebAssembly: `relief-wgpu web` translates the shaders to WGSL with it (relief_wgpu/web_export.py).
NAGA_WASM := naga-wasm@30.1.0

.PHONY: demo test setup system-deps lint clean

demo: $(STAMP)
	@mkdir -p out
	$(BIN)/relief-wgpu render -o out/demo.png

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

setup: $(STAMP)

system-deps:
	@tools/system-deps.sh

# compileall: as pip compiles a regular install. Where PYTHONDONTWRITEBYTECODE is set, an editable
# install's modules would otherwise be compiled again by every process (0.15 s of a cold render).
$(STAMP): pyproject.toml tools/system-deps.sh
	@tools/system-deps.sh
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check -e '.[test,gui,ray,exr]'
	$(BIN)/python -m compileall -q relief_wgpu
	npm install --silent --no-fund --no-audit --prefix $(VENV)/web $(NAGA_WASM)
	touch $(STAMP)

clean:
	rm -rf $(VENV) out .pytest_cache
