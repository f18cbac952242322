"""Property-based fuzzing of the spatial-concept commands: mutated step files through `concepts fit`,
mutated model files through `where` / `what` / `name`, and mutated EMLab runs through `import-emlab`
(the contract and the hostile values are in ``fuzzing.py``)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from .conftest import Cli
from .fuzzing import (
    FAST,
    SCALE,
    TRIED,
    check,
    hostile_numbers,
    hostile_strings,
    hostile_values,
    mutate,
    mutations,
    write,
)

pytestmark = pytest.mark.slow

FIT = ("--iterations", "2", "-L", "5", "-q")


@pytest.fixture(scope="module")
def records():
    from sceneman_cli.concepts.simulate import simulate_home

    steps, _ = simulate_home(40, seed=4, word_rate=0.5)
    return steps


@pytest.fixture(scope="module")
def model_arrays(records, tmp_path_factory):
    """The arrays of a small fitted model, and its metadata as a dictionary."""
    from sceneman_cli.concepts.model import SpatialConcepts
    from sceneman_cli.concepts.steps import Step

    path = tmp_path_factory.mktemp("fuzz_concepts") / "m.npz"
    SpatialConcepts(n_concepts=5, n_iter=3).fit([Step.model_validate(r) for r in records]).save(path)
    with np.load(path) as archive:
        arrays = {k: archive[k] for k in archive.files}
    return arrays, json.loads(str(arrays.pop("metadata")))


@settings(FAST, max_examples=20 * SCALE)
@given(changes=mutations, line=st.integers(0, 39))
def test_fuzz_concept_steps(tmp_path_factory, records, changes, line):
    lines = [json.loads(json.dumps(r)) for r in records]
    for path, value in changes:
        lines[line] = mutate(lines[line], path, value)
    steps = "".join(json.dumps(r) + "\n" for r in lines)
    steps_file = write(tmp_path_factory, "steps.jsonl", steps)
    check(Cli()("concepts", "fit", steps_file, "-o", steps_file.parent / "m.npz", *FIT))
    TRIED["concept steps"] += 1


array_damage = st.one_of(
    st.tuples(st.just("element"), st.integers(0, 10**6), hostile_numbers),
    st.tuples(st.just("text"), st.just(0), hostile_strings),
    st.tuples(st.just("shape"), st.integers(0, 6), st.just(None)),
    st.tuples(
        st.just("dtype"), st.sampled_from(["int8", "float16", "bool", "complex128", "U3"]), st.just(None)
    ),
)


def damaged(array: np.ndarray, damage) -> np.ndarray:
    kind, where, value = damage
    if kind == "element" and array.size:
        out = array.copy()
        try:
            out.flat[where % out.size] = value
        except (OverflowError, ValueError):  # NaN or 10^30 into an integer array: the array becomes floats
            out = out.astype(float)
            out.flat[where % out.size] = float(value)
        return out
    if kind == "text":
        return np.array(value)
    if kind == "shape":
        return array.ravel()[:where]
    if kind == "dtype" and array.dtype.kind != "U":
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # complex to real drops the imaginary part: that is the mutation
            return array.astype(where)
    return array


@settings(FAST, max_examples=20 * SCALE)
@given(
    damages=st.lists(st.tuples(st.integers(0, 20), array_damage), max_size=2),
    meta_changes=st.lists(
        st.tuples(st.lists(st.integers(0, 20), min_size=1, max_size=4), hostile_values), max_size=2
    ),
)
def test_fuzz_concept_models(tmp_path_factory, model_arrays, damages, meta_changes):
    arrays, meta = model_arrays
    arrays = dict(arrays)
    names = sorted(arrays)
    for index, damage in damages:
        key = names[index % len(names)]
        arrays[key] = damaged(arrays[key], damage)
    for path, value in meta_changes:
        meta = mutate(meta, path, value)
    model = tmp_path_factory.mktemp("fuzz") / "m.npz"
    np.savez(model, metadata=np.array(json.dumps(meta)), **arrays)
    cli = Cli()
    check(cli("concepts", "where", "cup", "-m", model))
    check(cli("concepts", "what", "the front of sink", "-m", model))
    check(cli("concepts", "name", "-m", model, "--at", "1.3,6.0,3.1", "--object", "cup"))
    TRIED["concept models"] += 1


def emlab_files() -> dict[str, str]:
    files = {"imagenet_synsets.tsv": "index\twnid\tnames\n0\tn1\tcup, mug\n1\tn2\tfridge\n2\tn3\tcrane\n"}
    for t in (1, 2, 3):
        files[f"position_data/{t}.txt"] = f"{t * 0.5} {-t}\n0.0 1.0\n"
        files[f"feature_vector/{t}.txt"] = f"1 {10 * t}\n2 0\n3 5\n"
    files["word/word2.txt"] = "In front of the fridge\n"
    return files


def replace_token(data: bytes, index: int, value: str) -> bytes:
    """``data`` with its index-th whitespace-separated token replaced, the lines kept."""
    lines = [line.split() for line in data.decode("utf-8", "surrogateescape").splitlines()] or [[]]
    places = [(i, j) for i, line in enumerate(lines) for j in range(len(line))] or [(0, None)]
    row, column = places[index % len(places)]
    if column is None:
        lines[row].append(value)
    else:
        lines[row][column] = value
    return "".join(" ".join(line) + "\n" for line in lines).encode("utf-8", "surrogateescape")


file_damage = st.one_of(
    st.tuples(st.just("token"), st.integers(0, 20), st.one_of(hostile_numbers.map(str), hostile_strings)),
    st.tuples(st.just("text"), st.just(0), hostile_strings),
    st.tuples(st.just("bytes"), st.just(0), st.binary(max_size=40)),
    st.tuples(
        st.just("rename"), st.just(0), st.sampled_from(["notes.txt", "01.txt", f"{10**25}.txt", "x.txt~"])
    ),
)


@settings(FAST, max_examples=20 * SCALE)
@given(damages=st.lists(st.tuples(st.integers(0, 20), file_damage), min_size=1, max_size=3))
def test_fuzz_emlab_runs(tmp_path_factory, damages):
    from sceneman_cli.concepts.steps import read_steps

    files = {name: text.encode() for name, text in emlab_files().items()}
    for index, (kind, where, value) in damages:
        name = sorted(files)[index % len(files)]
        if kind == "token":
            files[name] = replace_token(files[name], where, value)
        elif kind == "text":
            files[name] = value.encode("utf-8", "surrogateescape")
        elif kind == "bytes":
            files[name] = value
        elif "/" in name:
            files[name.rsplit("/", 1)[0] + "/" + value] = files.pop(name)
    root = tmp_path_factory.mktemp("emlab")
    for name, data in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_bytes(data)
    out = root / "steps.jsonl"
    result = Cli()("concepts", "import-emlab", root, "-o", out, "-q")
    check(result)
    if result.exit_code == 0:
        read_steps(out)  # what it writes, `concepts fit` accepts
    TRIED["emlab runs"] += 1
