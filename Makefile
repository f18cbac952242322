# The README's two commands are `make demo` and `make test`; both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: demo test lint models relation-models ner-model schemas bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/sceneman place datasets/scenes/kitchen_01.json "Put the apple tea to the left of the mint tea" \
		--seed $(SEED) --plot demo.png
	@echo "plot of the candidates and the chosen position: demo.png" >&2

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test: lint
	$(BIN)/python -m pytest -q

# Regenerates every shipped artifact from the seed: meshes, tabletop scenes, simulated demonstrations,
# the JSONL dataset, the default relation model, the NER training commands and the NER model.
models: relation-models ner-model

relation-models: $(STAMP)
	$(BIN)/sceneman gen-scenes -o datasets --seed $(SEED) --force --quiet
	$(BIN)/sceneman simulate-demos --scenes datasets/scenes -o datasets/demos --seed $(SEED) --quiet
	rm -f datasets/demos.jsonl.new
	$(BIN)/sceneman ingest datasets/demos -o datasets/demos.jsonl.new --quiet
	mv datasets/demos.jsonl.new datasets/demos.jsonl
	$(BIN)/sceneman fit datasets/demos.jsonl -o datasets/relations.yaml --quiet

ner-model: $(STAMP)
	$(BIN)/sceneman gen-commands -n 6000 --seed 1 --split train -o datasets/commands/train.jsonl --quiet
	$(BIN)/sceneman gen-commands -n 800 --seed 2 --split dev -o datasets/commands/dev.jsonl --quiet
	$(BIN)/sceneman train-ner datasets/commands/train.jsonl --dev datasets/commands/dev.jsonl -o datasets/ner \
		--seed 0 --quiet

schemas: $(STAMP)
	$(BIN)/python -m sceneman_cli.scene.schema > schemas/scene.schema.json.new
	mv schemas/scene.schema.json.new schemas/scene.schema.json

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py
	$(BIN)/python benchmarks/bench_language.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis

# Seed 001 (scene context): QSR calculi against QSRlib, side by side.
bench-qsr: $(STAMP)
	$(BIN)/python benchmarks/bench_qsr.py

# Seed 001 on the real KTH-3D-TOTAL subset beside the repository (not copied into it): the README's figure and
# tables. KTH=path/to/xml selects another copy of the dataset.
KTH ?= ../shared/datasets/kth3d_subset/xml
context-experiment: $(STAMP)
	$(BIN)/sceneman context experiment $(KTH) --protocol loof --protocol stf --seed $(SEED) \
		-o docs/figures/context_results.csv --plot docs/figures/context_experiment.png
	$(BIN)/sceneman context experiment $(KTH) --protocol loof --protocol stf --tp 10,60 --search local \
		--seed $(SEED) -o docs/figures/context_results_local_search.csv
