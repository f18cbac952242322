# The front page's two commands are `make demo` and `make test`; both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 0

.PHONY: demo test test-portable test-quick lint cli-docs models relation-models ner-model schemas bench bench-speed clean fuzz examples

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

# The suite on the other floating-point paths of this machine, as another CPU would compute: numpy's SIMD
# dispatch narrowed to its baseline (numpy >= 2.4 names feature groups: X86_V3 = AVX2 + FMA3, X86_V4 =
# AVX-512; older numpy reads the single names; names a machine lacks are ignored), then OpenBLAS's
# Sandybridge kernels (AVX without FMA). Each run first prints the dispatch and kernel it got.
NARROW_NUMPY := X86_V3 X86_V4 AVX512_ICL AVX512_SPR AVX2 FMA3 AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL
FLOAT_PATH := $(BIN)/python -c "import numpy, threadpoolctl; \
	u = getattr(numpy, '_core', None) or numpy.core; f, d = u._multiarray_umath.__cpu_features__, \
	u._multiarray_umath.__cpu_dispatch__; \
	print('numpy dispatch:', [k for k in d if f.get(k)] or 'baseline only', '| OpenBLAS:', \
	[i.get('architecture') for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas'])"
test-portable: $(STAMP)
	NPY_DISABLE_CPU_FEATURES="$(NARROW_NUMPY)" OPENBLAS_CORETYPE=Haswell $(FLOAT_PATH)
	NPY_DISABLE_CPU_FEATURES="$(NARROW_NUMPY)" OPENBLAS_CORETYPE=Haswell $(BIN)/python -m pytest -q $(PYTEST_ARGS)
	OPENBLAS_CORETYPE=Sandybridge $(FLOAT_PATH)
	OPENBLAS_CORETYPE=Sandybridge $(BIN)/python -m pytest -q $(PYTEST_ARGS)

# The suite without the tests marked slow (a quick check while working; `make test` runs everything).
test-quick: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# Regenerates every shipped artifact from the seed: meshes, tabletop scenes, simulated demonstrations,
# the JSONL dataset, the default relation model, the NER training commands and the NER model.
models: relation-models ner-model

relation-models: $(STAMP)
	$(BIN)/sceneman gen-scenes -o datasets --seed $(SEED) --force --quiet
	$(BIN)/sceneman simulate-demos --scenes datasets/scenes -o datasets/demos --seed $(SEED) --scale 3 --quiet
	rm -f datasets/demos.new.jsonl
	$(BIN)/sceneman ingest datasets/demos -o datasets/demos.new.jsonl --quiet
	mv datasets/demos.new.jsonl datasets/demos.jsonl
	$(BIN)/sceneman fit datasets/demos.jsonl -o datasets/relations.yaml --plot datasets/relations.png --quiet

ner-model: $(STAMP)
	$(BIN)/sceneman gen-commands -n 6000 --seed 1 --split train -o datasets/commands/train.jsonl --quiet
	$(BIN)/sceneman gen-commands -n 800 --seed 2 --split dev -o datasets/commands/dev.jsonl --quiet
	$(BIN)/sceneman train-ner datasets/commands/train.jsonl --dev datasets/commands/dev.jsonl -o datasets/ner \
		--seed 0 --quiet

# The command reference, generated from the commands' own help (a test keeps it current).
cli-docs: $(STAMP)
	$(BIN)/python -m sceneman_cli.cli.reference > docs/cli.md.new
	mv docs/cli.md.new docs/cli.md

schemas: $(STAMP)
	$(BIN)/python -m sceneman_cli.scene.schema > schemas/scene.schema.json.new
	mv schemas/scene.schema.json.new schemas/scene.schema.json

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py
	$(BIN)/python benchmarks/bench_language.py
	$(BIN)/python benchmarks/bench_speed.py

# The speed figures alone (--quick: fewer repeats, fit at 10k lines only).
bench-speed: $(STAMP)
	$(BIN)/python benchmarks/bench_speed.py $(BENCH_ARGS)

# A larger property-based campaign than the suite's (new random inputs each run; prints how many it tried).
fuzz: $(STAMP)
	SCENEMAN_FUZZ_SCALE=30 $(BIN)/python -m pytest -q tests/test_fuzz*.py

# The small dataset in examples/, ingested from the example scenes and recording folder.
examples: $(STAMP)
	rm -f examples/demos.new.jsonl
	$(BIN)/sceneman ingest examples/before.json examples/after.json -r left -t apple_tea --ref mint_tea \
		-o examples/demos.new.jsonl --quiet
	$(BIN)/sceneman ingest examples/recordings -o examples/demos.new.jsonl --quiet
	mv examples/demos.new.jsonl examples/demos.jsonl

# Spatial concepts. EMLAB is the shared real run, read in place (never copied here).
EMLAB ?= ../shared/datasets/spco_emlab
SPCO ?= ../shared/datasets/spcodataset
CONCEPTS := build/concepts
.PHONY: concepts-schema concepts-figures concepts-tables bench-concepts

concepts-schema: $(STAMP)
	$(BIN)/python -m sceneman_cli.concepts.schema > schemas/steps.schema.json.new
	mv schemas/steps.schema.json.new schemas/steps.schema.json

# The maps of docs/concepts.md: the simulated home and the EMLab office (seed 0, 100 sweeps each).
concepts-figures: $(STAMP)
	mkdir -p $(CONCEPTS) docs/concepts
	$(BIN)/sceneman concepts simulate -n 2000 --seed 0 -o $(CONCEPTS)/sim.jsonl --truth $(CONCEPTS)/truth.json -q
	$(BIN)/sceneman concepts fit $(CONCEPTS)/sim.jsonl -o $(CONCEPTS)/sim.npz --seed 0 -q
	$(BIN)/sceneman concepts plot -m $(CONCEPTS)/sim.npz --steps $(CONCEPTS)/sim.jsonl -o docs/concepts/sim_map.png -q
	$(BIN)/sceneman concepts import-emlab $(EMLAB) -o $(CONCEPTS)/emlab.jsonl -q
	$(BIN)/sceneman concepts fit $(CONCEPTS)/emlab.jsonl -o $(CONCEPTS)/emlab.npz --seed 0 -q
	$(BIN)/sceneman concepts plot -m $(CONCEPTS)/emlab.npz --steps $(CONCEPTS)/emlab.jsonl \
		--map $(EMLAB)/map/emlab.yaml -o docs/concepts/emlab_map.png -q

# The tables of docs/concepts.md (about 1 min for the simulated home, 5-10 min for EMLab, 4 min for SpCoDataset).
concepts-tables: $(STAMP)
	mkdir -p docs/concepts $(CONCEPTS)/spco
	$(BIN)/sceneman concepts import-spco $(SPCO)/albertB -o $(CONCEPTS)/spco/albertB.jsonl -q
	$(BIN)/sceneman concepts import-spco $(SPCO)/SIGVerseV2 --scale 0.01 \
		--place-codes ge,teb,tew,hd,sf,kt,dd,go,tv -o $(CONCEPTS)/spco/SIGVerseV2.jsonl -q
	for home in $(SPCO)/SIGVerseV3/similar/3LDK_small/3LDK_*; do \
		$(BIN)/sceneman concepts import-spco $$home -o $(CONCEPTS)/spco/$$(basename $$home).jsonl -q || exit 1; done
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m sceneman_cli.concepts.experiments spco $(CONCEPTS)/spco/*.jsonl \
		--seeds 5 --json docs/concepts/spco_results.json --png docs/concepts/spco_ari.png
	$(BIN)/python -m sceneman_cli.concepts.experiments sim --seeds 5 --json docs/concepts/sim_results.json
	$(BIN)/python -m sceneman_cli.concepts.experiments emlab --steps $(EMLAB) --seeds 5 \
		--json docs/concepts/emlab_results.json

# One BLAS thread: on this shared 2-core machine OpenBLAS threads slow the (N, L) products down.
bench-concepts: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python benchmarks/bench_concepts.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis

# Camera data collection (capture/): the detection picture of docs/camera.md and the accuracy benchmark.
.PHONY: capture-figure capture-examples bench-capture
capture-figure: $(STAMP)
	$(BIN)/python benchmarks/bench_capture.py --figure docs/capture_detections.png

# The rendered camera examples of the docs (a photo, its intrinsics, chessboard views, a recording to replay).
capture-examples: $(STAMP)
	rm -rf examples/capture.new
	$(BIN)/python benchmarks/bench_capture.py --examples examples/capture.new
	printf 'b\na\nq\n' > examples/capture.new/keys.txt
	rm -rf examples/capture && mv examples/capture.new examples/capture

bench-capture: $(STAMP)
	$(BIN)/python benchmarks/bench_capture.py

# Scene context: QSR calculi against QSRlib, side by side.
bench-qsr: $(STAMP)
	$(BIN)/python benchmarks/bench_qsr.py

# Scene context on the real KTH-3D-TOTAL subset beside the repository (not copied into it): docs/context.md's figures and
# tables. KTH=path/to/xml selects another copy of the dataset.
KTH ?= ../shared/datasets/kth3d_subset/xml
context-experiment: $(STAMP)
	$(BIN)/sceneman context experiment $(KTH) --protocol loof --protocol stf --seed $(SEED) \
		--pa 0 --pa 25 --pa 50 --pa 75 --pa 90 --tp 60 --tp 100 --fusion calibrated --fusion paper -j 1 \
		-o docs/figures/context_results.csv --plot docs/figures/context_experiment.png \
		--reliability docs/figures/context_reliability.png
	$(BIN)/sceneman context experiment $(KTH) --protocol loof --protocol stf --seed $(SEED) \
		--pa 0 --pa 25 --pa 50 --pa 75 --pa 100 --tp 10 --tp 60 --tp 100 --fusion paper -o docs/figures/context_results_paper_grid.csv
	$(BIN)/sceneman context experiment $(KTH) --protocol loof --protocol stf --tp 10 --tp 60 --search local \
		--fusion paper --seed $(SEED) -o docs/figures/context_results_local_search.csv

# Placement judged by geometry alone (see docs/placement.md, "Placements people accept"): structured requests on six
# new layouts of the shipped objects, then the hand-written commands (structured and end to end), the hard-geometry
# and the compound sets last.
.PHONY: placement-eval
placement-eval: $(STAMP)
	rm -rf .placement-eval && $(BIN)/sceneman gen-scenes -o .placement-eval --seed 1 --quiet
	$(BIN)/sceneman eval-placement --scenes .placement-eval/scenes --per-relation 25 --seed 1 > placement_eval_layouts.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/commands.jsonl > placement_eval_commands.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/holdout.jsonl > placement_eval_holdout.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/holdout2.jsonl > placement_eval_holdout2.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/hard.jsonl > placement_eval_hard.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/compound.jsonl > placement_eval_compound.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/hard2.jsonl > placement_eval_hard2.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/compound2.jsonl > placement_eval_compound2.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/hard3.jsonl > placement_eval_hard3.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/compound3.jsonl > placement_eval_compound3.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/hard4.jsonl > placement_eval_hard4.json
	$(BIN)/sceneman eval-placement datasets/placement_eval/compound4.jsonl > placement_eval_compound4.json
