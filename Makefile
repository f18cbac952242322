# The README's two commands are `make demo` and `make test`; both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: demo test lint models schemas bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/sceneman place datasets/scenes/kitchen_01.json --relation left --target apple_tea --ref mint_tea \
		--seed $(SEED) --plot demo.png
	@echo "plot of the candidates and the chosen position: demo.png" >&2

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test: lint
	$(BIN)/python -m pytest -q

# Regenerates every shipped artifact from the seed: meshes, tabletop scenes, simulated demonstrations,
# the JSONL dataset and the default relation model.
models: $(STAMP)
	$(BIN)/sceneman gen-scenes -o datasets --seed $(SEED) --quiet
	$(BIN)/sceneman simulate-demos --scenes datasets/scenes -o datasets/demos --seed $(SEED) --quiet
	rm -f datasets/demos.jsonl.new
	$(BIN)/sceneman ingest datasets/demos -o datasets/demos.jsonl.new --quiet
	mv datasets/demos.jsonl.new datasets/demos.jsonl
	$(BIN)/sceneman fit datasets/demos.jsonl -o datasets/relations.yaml --quiet

schemas: $(STAMP)
	$(BIN)/python -m sceneman_cli.scene.schema > schemas/scene.schema.json.new
	mv schemas/scene.schema.json.new schemas/scene.schema.json

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
