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
	$(BIN)/sceneman simulate-demos --scenes datasets/scenes -o datasets/demos --seed $(SEED) --scale 3 --quiet
	rm -f datasets/demos.jsonl.new
	$(BIN)/sceneman ingest datasets/demos -o datasets/demos.jsonl.new --quiet
	mv datasets/demos.jsonl.new datasets/demos.jsonl
	$(BIN)/sceneman fit datasets/demos.jsonl -o datasets/relations.yaml --plot datasets/relations.png --quiet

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

# Placement judged by geometry alone (see README "Placements people accept"): structured requests on six
# new layouts of the shipped objects, then the hand-written commands (structured and end to end).
.PHONY: placement-eval
placement-eval: $(STAMP)
	rm -rf .placement-eval && $(BIN)/sceneman gen-scenes -o .placement-eval --seed 1 --quiet
	$(BIN)/sceneman eval-placement --scenes .placement-eval/scenes --per-relation 25 --seed 1 > placement_eval_layouts.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/commands.jsonl > placement_eval_commands.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/holdout.jsonl > placement_eval_holdout.json
