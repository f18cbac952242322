# The README's two commands are `make demo` and `make test`; both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: demo test lint models relation-models ner-model schemas bench bench-speed clean fuzz examples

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
	$(BIN)/python benchmarks/bench_speed.py

# Issue 10's speed figures alone (--quick: fewer repeats, fit at 10k lines only).
bench-speed: $(STAMP)
	$(BIN)/python benchmarks/bench_speed.py $(BENCH_ARGS)

# A larger property-based campaign than the suite's (new random inputs each run; prints how many it tried).
fuzz: $(STAMP)
	SCENEMAN_FUZZ_SCALE=20 $(BIN)/python -m pytest -q -s tests/test_fuzz.py

# The small dataset in examples/, ingested from the example scenes and recording folder.
examples: $(STAMP)
	rm -f examples/demos.jsonl.new
	$(BIN)/sceneman ingest examples/before.json examples/after.json -r left -t apple_tea --ref mint_tea \
		-o examples/demos.jsonl.new --quiet
	$(BIN)/sceneman ingest examples/recordings -o examples/demos.jsonl.new --quiet
	mv examples/demos.jsonl.new examples/demos.jsonl

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
