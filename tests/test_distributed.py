"""`--scheduler`: the experiment grids and `place --batch` on a dask.distributed cluster write what the local
run writes, byte for byte; a bad or unreachable address, or dask missing, is one line and exit 2."""

from __future__ import annotations

import json
import sys
import time

import pytest

from tests.conftest import REPO
from tests.desk_fixtures import desk_scenes, write_jsonl
from tests.test_concepts_cli import _small_office_run

EXAMPLES_SCENE = REPO / "examples" / "scene.json"


@pytest.fixture(scope="module")
def scheduler():
    """One cluster for the module, in this process (no start-up of worker processes): the tasks are still
    pickled to it, as to a worker on another machine. One worker thread: a task's warnings are recorded
    process-wide, so one task runs at a time in a worker process (as `dask worker --nthreads 1` gives)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
        worker_dashboard_address=None,
    )  # fmt: skip
    yield cluster.scheduler_address
    cluster.close()


def test_context_experiment_on_a_cluster_writes_the_local_csv(cli, scheduler, tmp_path):
    data = write_jsonl(tmp_path / "desks.jsonl", desk_scenes(per_person=3, seed=2))
    args = ["context", "experiment", data, "--protocol", "loof", "--folds", "2", "--pa", "0", "--pa", "50",
            "--tp", "100", "--fusion", "paper", "--seed", "3", "-q"]  # fmt: skip
    local, remote = tmp_path / "local.csv", tmp_path / "remote.csv"
    assert cli(*args, "-o", local, "--jobs", "1").exit_code == 0
    result = cli(*args, "-o", remote, "--scheduler", scheduler)
    assert result.exit_code == 0, result.stderr
    assert remote.read_bytes() == local.read_bytes()
    assert len(local.read_text().splitlines()) == 1 + 2 * 5 * 2  # 2 folds (a task each) x 5 models x 2 PA


def test_concept_experiment_folds_on_a_cluster_give_the_local_figures(scheduler, tmp_path, capsys):
    from sceneman_cli.concepts.experiments import main

    run = _small_office_run(tmp_path / "run")
    options = ["emlab", "--steps", str(run), "--seeds", "1", "--iterations", "2"]
    main([*options, "--json", str(tmp_path / "local.json")])
    local_table = capsys.readouterr().out
    main([*options, "--json", str(tmp_path / "remote.json"), "--scheduler", scheduler])
    assert capsys.readouterr().out == local_table
    assert (tmp_path / "remote.json").read_bytes() == (tmp_path / "local.json").read_bytes()
    assert len(json.loads((tmp_path / "local.json").read_text())) == 1  # the seed's four folds, one run


def test_place_batch_on_a_cluster_answers_in_line_order(cli, scheduler, scene_file, monkeypatch):
    import sceneman_cli.placement.requests as requests

    scene = scene_file.name  # relative to the batch file's folder
    queries = [
        {"scene": scene, "relation": "left", "target": "apple_tea", "references": ["mint_tea"]},
        {"scene": scene, "relation": "between", "target": "tomato_soup", "references": ["milk", "mint_tea"]},
        {"scene": "missing.json", "relation": "left", "target": "milk", "references": ["mint_tea"]},
        {"scene": scene, "relation": "on_top", "target": "apple_tea", "references": ["mint_tea"], "seed": 3},
        {"scene": scene, "relation": "right", "target": "milk", "references": ["orange_juice"], "seed": 5},
    ]
    batch = scene_file.parent / "queries.jsonl"
    batch.write_text("".join(json.dumps(q) + "\n" for q in queries) + "not json\n")
    # blocks of 2 lines: three tasks
    monkeypatch.setattr(requests, "BATCH_BLOCK", 2)
    local = cli("place", "--batch", batch, "-q")
    remote = cli("place", "--batch", batch, "-q", "--scheduler", scheduler)
    assert remote.exit_code == local.exit_code == 2  # the missing scene and the bad line
    assert remote.stdout == local.stdout
    lines = [json.loads(line) for line in local.stdout.splitlines()]
    assert [line["line"] for line in lines] == [1, 2, 3, 4, 5, 6]
    assert ["missing.json" in line.get("error", "") for line in lines] == [
        False,
        False,
        True,
        False,
        False,
        False,
    ]
    assert "position" in lines[0] and "error" in lines[5]


def test_a_bad_address_is_one_line_before_any_work(cli, tmp_path):
    data = write_jsonl(tmp_path / "desks.jsonl", desk_scenes(per_person=2))
    for address, command in [
        ("localhost:8786", ["context", "experiment", data, "-o", tmp_path / "r.csv"]),
        ("tcp://host:99999", ["place", "--batch", tmp_path / "q.jsonl"]),
    ]:
        result = cli(*command, "--scheduler", address)
        [line] = result.stderr.splitlines()
        assert result.exit_code == 2 and "--scheduler: expected a dask scheduler address such as" in line
        assert repr(address) in line
    assert not (tmp_path / "r.csv").exists()


def test_an_unreachable_scheduler_is_one_line_within_the_connect_timeout(cli, tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    import sceneman_cli.parallel as parallel

    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT", 0.5)
    batch = tmp_path / "q.jsonl"
    batch.write_text(json.dumps({"scene": "s.json", "relation": "left", "target": "a", "references": ["b"]}))
    start = time.monotonic()
    result = cli("place", "--batch", batch, "--scheduler", "tcp://127.0.0.1:9")  # the discard port
    [line] = result.stderr.splitlines()
    assert result.exit_code == 2 and "--scheduler: cannot reach a dask scheduler at tcp://127.0.0.1:9" in line
    assert time.monotonic() - start < 5


def test_without_dask_the_error_says_what_to_install(cli, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed raises ImportError
    data = write_jsonl(tmp_path / "desks.jsonl", desk_scenes(per_person=2))
    result = cli("context", "experiment", data, "-o", tmp_path / "r.csv", "--scheduler", "tcp://host:8786")
    [line] = result.stderr.splitlines()
    assert result.exit_code == 2 and "pip install 'sceneman[distributed]'" in line


def test_jobs_and_scheduler_are_for_a_batch(cli):
    result = cli("place", EXAMPLES_SCENE, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea", "--jobs", "2")
    assert (
        result.exit_code == 2 and "--jobs and --scheduler answer the lines of a --batch file" in result.stderr
    )


def test_the_experiments_script_refuses_a_bad_scheduler_in_one_line(tmp_path, capsys):
    from sceneman_cli.concepts.experiments import main

    with pytest.raises(SystemExit) as exit_info:
        main(["sim", "--seeds", "1", "--scheduler", "8786"])
    [line] = capsys.readouterr().err.splitlines()
    assert exit_info.value.code == 2 and "--scheduler: expected a dask scheduler address" in line


BUILT = []


def _costly() -> object:
    BUILT.append(object())
    return BUILT[-1]


def test_a_factory_runs_once_per_process_and_run():
    import pickle

    from sceneman_cli.parallel import OncePerProcess

    run = OncePerProcess(_costly)
    shipped = pickle.loads(pickle.dumps(run))  # what a worker gets with each task
    assert shipped() is run() is BUILT[0] and len(BUILT) == 1
    assert OncePerProcess(_costly)() is BUILT[1]  # another run builds its own
