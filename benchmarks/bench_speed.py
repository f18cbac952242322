"""Speed of placement, start-up and `sceneman qsr`, figures and ratios side by side in one run
(`make bench-speed`); the machine may be shared, so the ratios are what to read.

* place / numpy floor per relation, K = 1000, on every shipped scene (the floor: drawing K candidates
  from the relation's distribution and scoring them in plain numpy, plus the frame transform);
* place on synthetic scenes of N = 10 / 50 / 200 / 1,000 boxes (on a table that grows with N) and with
  K = 100 / 1,000 / 10,000 candidates, with the growth exponents d log t / d log N and d log t / d log K;
* a fresh scene's first placement (its geometry not yet built) at 10 and 1,999 boxes;
* cold structured `place` and cold `place "command"` next to `python -c "import typer"`;
* `place --batch` of 1,000 structured lines naming scene files, per query against the floor, against
  the same queries in-process and against separate calls (estimated from a sample of them);
* `sceneman qsr` (tpcc + rcc8 + cardir on 20,000 states, one process) against QSRlib's in-process
  request (the peer in ../shared/peers/qsrlib_py3; skipped when it is missing);
* parse throughput (commands/s grounded in their scenes);
* `sceneman fit` wall time and peak RSS at 10k and 100k lines (``--quick``: 10k only);

and at the end the table of the aims those ratios are held to, each marked met or not.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_core import compile_bytecode, median_time, wall  # run as a script: benchmarks/ is on the path

from sceneman_cli.relation_catalog import RELATIONS as BUILTIN_RELATIONS

REPO = Path(__file__).resolve().parents[1]
SCENES = sorted((REPO / "datasets" / "scenes").glob("*.json"))
SCENEMAN = str(Path(sys.executable).with_name("sceneman"))
RELATIONS = list(BUILTIN_RELATIONS)  # the twelve, in the catalogue's order


def request_for(scene, relation: str, models=None) -> tuple[str, list[str]]:
    """A fixed request per scene and relation: movable objects in file order, the target followed by its
    references; with ``models``, the first such request with a feasible placement at seed 0 (a request
    with none checks every candidate by definition: :func:`bench_infeasible` times those)."""
    from sceneman_cli.errors import JobFailed
    from sceneman_cli.placement.placer import place

    movable = [o.id for o in scene.objects if o.movable]
    count = {"between": 2, "among": 3}.get(relation, 1)
    requests = [
        (movable[k], [movable[(k + i) % len(movable)] for i in range(1, 1 + count)])
        for k in range(len(movable))
    ]
    if models is None:
        return requests[0]
    for target, refs in requests:
        try:
            place(scene, relation, target, refs, models, samples=1000, seed=0)
            return target, refs
        except JobFailed:
            continue
    return requests[0]


def numpy_floor(distribution, frame, samples: int, seed: int) -> None:
    """Draw and score ``samples`` candidates in plain numpy (Cholesky Gaussian, von Mises with np.i0)."""
    rng = np.random.default_rng(seed)
    chol = np.linalg.cholesky(distribution.cov_rh_)
    rh = distribution.mean_rh_ + rng.standard_normal((samples, 2)) @ chol.T
    phi = rng.vonmises(distribution.mu_phi_, distribution.kappa_, samples)
    z = np.linalg.solve(chol, (rh - distribution.mean_rh_).T)
    log_rh = -0.5 * np.sum(z**2, axis=0) - np.log(2 * np.pi) - np.log(np.diag(chol)).sum()
    log_phi = distribution.kappa_ * np.cos(phi - distribution.mu_phi_) - np.log(
        2 * np.pi * np.i0(distribution.kappa_)
    )
    coords = np.column_stack([rh[:, 0], phi, rh[:, 1]])
    frame.to_cartesian(coords)
    return log_rh + log_phi


def frame_for(scene, models, relation, target, refs):
    from sceneman_cli.relations.frames import RelationFrame
    from sceneman_cli.scene.geometry import aabb_of, reference_aabb

    box = aabb_of(scene, scene.get(target))
    return RelationFrame.build(
        models.frame(relation), reference_aabb(scene, refs), box.bottom_centroid, box.size
    )


def bench_relations(models, repeat: int) -> dict:
    from sceneman_cli.errors import JobFailed
    from sceneman_cli.placement.placer import place
    from sceneman_cli.scene import load_scene

    print(f"place / numpy floor, K = 1000, median of {repeat} seeds, every shipped scene:")
    print(f"  {'relation':<13}" + "".join(f"{s.stem:>13}" for s in SCENES) + f"{'median':>9}")
    scenes = [load_scene(s) for s in SCENES]
    for scene in scenes:  # first calls build meshes and caches: not what a loop of queries pays
        place(scene, "left", *request_for(scene, "left"), models, seed=0)
    per_relation = {}
    for relation in RELATIONS:
        ratios = []
        for scene in scenes:
            target, refs = request_for(scene, relation, models)
            frame = frame_for(scene, models, relation, target, refs)
            dist = models.get(relation)

            def run(seed, scene=scene, relation=relation, target=target, refs=refs):
                try:
                    place(scene, relation, target, refs, models, samples=1000, seed=seed)
                except JobFailed:
                    pass

            placed = median_time(run, repeat)
            floor = median_time(lambda s, d=dist, f=frame: numpy_floor(d, f, 1000, s), 4 * repeat)
            ratios.append(placed / floor)
        per_relation[relation] = statistics.median(ratios)
        print(
            f"  {relation:<13}" + "".join(f"{r:>13.1f}" for r in ratios) + f"{per_relation[relation]:>9.1f}"
        )
    values = list(per_relation.values())
    worst = max(per_relation, key=per_relation.get)
    print(f"  median over relations {statistics.median(values):.1f} (aim <= 8), "
          f"worst relation {worst} {per_relation[worst]:.1f} (aim <= 15)")  # fmt: skip
    bench_infeasible(scenes, models)
    return {
        "in-process median place / floor": (statistics.median(values), "<=", 8),
        f"worst relation ({worst}) place / floor": (per_relation[worst], "<=", 15),
    }


def bench_infeasible(scenes, models) -> None:
    """Requests with no feasible candidate check all K by definition: their place / floor ratio."""
    from sceneman_cli.errors import JobFailed
    from sceneman_cli.placement.placer import place

    ratios = []
    for scene in scenes:
        for relation in RELATIONS:
            target, refs = request_for(scene, relation)
            try:
                place(scene, relation, target, refs, models, samples=1000, seed=0)
                continue
            except JobFailed:
                pass
            frame, dist = frame_for(scene, models, relation, target, refs), models.get(relation)
            start = time.perf_counter()
            try:
                place(scene, relation, target, refs, models, samples=1000, seed=0)
            except JobFailed:
                pass
            placed = time.perf_counter() - start
            ratios.append(placed / median_time(lambda s, d=dist, f=frame: numpy_floor(d, f, 1000, s), 9))
    if ratios:
        print(f"  {len(ratios)} of the first-in-file requests have no feasible candidate (all 1000 checked): "
              f"place / floor median {statistics.median(ratios):.0f}, max {max(ratios):.0f}")  # fmt: skip


def grid_scene(n: int, seed: int = 0):
    """``n`` boxes (of 4-8 cm) on a square table that grows with ``n`` (about 0.25 m per box each way)."""
    from sceneman_cli.scene.model import scene_from_data

    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(n))
    half = 0.125 * side
    objects = [
        {"id": "table", "name": "table", "position": [0, 0, 0.35], "movable": False,
         "geometry": {"type": "box", "size": [2 * half + 0.3, 2 * half + 0.3, 0.7]}}
    ]  # fmt: skip
    for i in range(n):
        row, col = divmod(i, side)
        size = rng.uniform(0.04, 0.08, 3)
        x = -half + 0.125 + 0.25 * col + rng.uniform(-0.04, 0.04)
        y = -half + 0.125 + 0.25 * row + rng.uniform(-0.04, 0.04)
        yaw = rng.uniform(-np.pi, np.pi)
        objects.append({
            "id": f"box_{i}", "name": f"box {i}", "position": [x, y, 0.7 + size[2] / 2],
            "orientation": [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)],
            "geometry": {"type": "box", "size": [float(v) for v in size]},
        })  # fmt: skip
    return scene_from_data({"version": 1, "objects": objects}, "grid", REPO, check_meshes=False)


def exponent(xs, ts) -> float:
    return float(np.polyfit(np.log(xs), np.log(ts), 1)[0])


def bench_scaling(models, repeat: int) -> None:
    from sceneman_cli.placement.placer import place

    ns, ks = (10, 50, 200, 1000), (100, 1000, 10000)
    print(f"place at N objects x K candidates (left of a neighbour; median of {repeat} seeds, ms):")
    print(f"  {'N':>6}" + "".join(f"{'K=' + str(k):>10}" for k in ks))
    table = np.zeros((len(ns), len(ks)))
    for i, n in enumerate(ns):
        scene = grid_scene(n)
        target, ref = "box_0", "box_1"
        place(scene, "left", target, [ref], models, samples=100, seed=0)  # first call builds caches
        for j, k in enumerate(ks):
            table[i, j] = median_time(
                lambda s, scene=scene, k=k: place(scene, "left", "box_0", ["box_1"], models, k, seed=s),
                repeat,
            )
        print(f"  {n:>6}" + "".join(f"{1000 * t:>10.1f}" for t in table[i]))
    for j, k in enumerate(ks):
        print(f"  K={k}: growth exponent in N {exponent(ns, table[:, j]):.2f}; "
              f"N=1000 / N=10 = {table[-1, j] / table[0, j]:.1f} (aim <= 3)")  # fmt: skip
    for i, n in enumerate(ns):
        print(f"  N={n}: growth exponent in K {exponent(ks, table[i]):.2f}")


def bench_fresh(models, repeat: int = 5) -> dict:
    """The first placement on a scene just loaded (its geometry not built yet), at 10 and 1,999 boxes."""
    from sceneman_cli.placement.placer import place

    place(grid_scene(10, seed=99), "left", "box_0", ["box_1"], models, seed=0)  # imports, model caches
    first, built = {}, {}
    for n in (10, 1999):
        scenes = [grid_scene(n, seed=seed) for seed in range(repeat)]  # new scene objects: nothing cached
        start = time.perf_counter()
        grid_scene(n)
        built[n] = time.perf_counter() - start
        first[n] = median_time(lambda i, scenes=scenes: place(scenes[i], "left", "box_0", ["box_1"], models,
                                                               seed=0), repeat)  # fmt: skip
    ratio = first[1999] / first[10]
    print(f"fresh scene, first placement (median of {repeat} new scenes): 10 boxes "
          f"{1000 * first[10]:.1f} ms, 1,999 boxes {1000 * first[1999]:.1f} ms ({ratio:.1f}x, aim <= 4x); "
          f"validating the scene itself {1000 * built[10]:.1f} / {1000 * built[1999]:.0f} ms")  # fmt: skip
    return {"fresh 1,999-box / 10-box first placement": (ratio, "<=", 4)}


def bench_cold() -> dict:
    scene = str(REPO / "datasets" / "scenes" / "kitchen_01.json")
    typer_time = wall([sys.executable, "-c", "import typer"], 5)
    structured = wall([SCENEMAN, "place", scene, "-r", "left", "-t", "apple_tea", "--ref", "mint_tea"], 3)
    command = wall([SCENEMAN, "place", scene, "put the apple tea left of the mint tea"], 3)
    print(f"cold start: `import typer` {1000 * typer_time:.0f} ms; structured place "
          f"{1000 * structured:.0f} ms ({structured / typer_time:.1f}x, aim <= 8x); "
          f"command place {1000 * command:.0f} ms "
          f"({command / typer_time:.1f}x)")  # fmt: skip
    return {"cold structured place / import typer": (structured / typer_time, "<=", 8)}


def batch_queries(models, n: int) -> tuple[list[dict], list[float]]:
    """``n`` structured lines naming the shipped scene files (the in-process requests of every scene and
    relation, in turn, each line its own seed), and each line's numpy floor (s)."""
    from sceneman_cli.scene import load_scene

    requests = []
    for path in SCENES:
        scene = load_scene(path)
        for relation in RELATIONS:
            target, refs = request_for(scene, relation, models)
            frame, dist = frame_for(scene, models, relation, target, refs), models.get(relation)
            floor = median_time(lambda s, d=dist, f=frame: numpy_floor(d, f, 1000, s), 9)
            requests.append(({"scene": str(path), "relation": relation, "target": target, "references": refs},
                             floor))  # fmt: skip
    picked = [requests[i % len(requests)] for i in range(n)]
    return [{**query, "seed": i} for i, (query, _) in enumerate(picked)], [floor for _, floor in picked]


def bench_batch(models, n: int = 1000, sample: int = 5) -> dict:
    from sceneman_cli.errors import JobFailed
    from sceneman_cli.placement.placer import place
    from sceneman_cli.scene import load_scene

    queries, floors = batch_queries(models, n)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "queries.jsonl"
        path.write_text("".join(json.dumps(q) + "\n" for q in queries))
        start = time.perf_counter()
        subprocess.run([SCENEMAN, "place", "--batch", str(path)], capture_output=True)
        batched = time.perf_counter() - start
    scenes = {str(p): load_scene(p) for p in SCENES}
    for q in queries[: len(SCENES) * len(RELATIONS)]:  # warm, as the batch's first lines on each scene
        with contextlib.suppress(JobFailed):
            place(scenes[q["scene"]], q["relation"], q["target"], q["references"], models, seed=q["seed"])
    start = time.perf_counter()
    for q in queries:
        with contextlib.suppress(JobFailed):
            place(scenes[q["scene"]], q["relation"], q["target"], q["references"], models, seed=q["seed"])
    in_process = time.perf_counter() - start
    start = time.perf_counter()
    for q in queries[:sample]:
        cmd = [
            SCENEMAN,
            "place",
            q["scene"],
            "-r",
            q["relation"],
            "-t",
            q["target"],
            "--seed",
            str(q["seed"]),
        ]
        subprocess.run(cmd + [a for r in q["references"] for a in ("--ref", r)], capture_output=True)
    separate = (time.perf_counter() - start) / sample * n
    per_floor = batched / sum(floors)
    print(f"--batch of {n} structured lines naming the {len(SCENES)} scene files (K = 1000): "
          f"{batched:.1f} s, {per_floor:.1f}x the floor per query (aim <= 10x; the start-up included); "
          f"the same queries in-process on loaded scenes {in_process:.1f} s ({batched / in_process:.2f}x); "
          f"{n} separate calls (estimated from {sample}) {separate:.0f} s "
          f"({separate / batched:.0f}x the batch)")  # fmt: skip
    return {"--batch with scene paths, per query / floor": (per_floor, "<=", 10)}


def bench_qsr() -> dict:
    """One `sceneman qsr` process against QSRlib's in-process request, as `make bench-qsr` times them."""
    import bench_qsr

    if not bench_qsr.QSRLIB.exists():
        print(f"sceneman qsr against QSRlib: skipped ({bench_qsr.QSRLIB} not found)")
        return {}
    sys.path.insert(0, str(bench_qsr.QSRLIB))
    import warnings

    from sceneman_cli.context.traces import trace_from_csv

    warnings.simplefilter("ignore", SyntaxWarning)
    text = bench_qsr.random_csv(20_000)
    with tempfile.TemporaryDirectory() as tmp:
        csv_path = Path(tmp) / "trace.csv"
        csv_path.write_text(text)
        cmd = [SCENEMAN, "qsr", str(csv_path), "-c", "tpcc", "-c", "rcc8", "-c", "cardir", "--format", "tsv",
               "-o", str(Path(tmp) / "out.tsv")]  # fmt: skip
        ours = wall(cmd, 3)
    world = bench_qsr.qsrlib_world(trace_from_csv(text, "bench"))
    start = time.perf_counter()
    bench_qsr.qsrlib_request(world, ["tpcc", "rcc8", "cardir"])
    theirs = time.perf_counter() - start
    print(f"sceneman qsr, tpcc + rcc8 + cardir on 20,000 states, one process (median of 3): {ours:.2f} s; "
          f"QSRlib in-process request {theirs:.2f} s; {theirs / ours:.1f}x (aim >= 15x)")  # fmt: skip
    return {"QSRlib / sceneman qsr end to end": (theirs / ours, ">=", 15)}


def bench_parse() -> None:
    from sceneman_cli.language.pipeline import CommandParser
    from sceneman_cli.scene import load_scene

    cases_path = REPO / "datasets" / "language_eval" / "cases.jsonl"
    cases = [json.loads(line) for line in cases_path.read_text().splitlines()]
    scenes = {c["scene"]: load_scene(cases_path.parent / c["scene"]) for c in cases}
    parser = CommandParser()
    commands = [c["command"] for c in cases]
    for c in cases[:5]:
        parser.parse(c["command"], scenes[c["scene"]])
    start = time.perf_counter()
    entities = parser.entities(commands)
    ner = time.perf_counter() - start
    start = time.perf_counter()
    for c, ents in zip(cases, entities, strict=True):
        try:
            parser.parse(c["command"], scenes[c["scene"]], entities=ents)
        except Exception:  # an ungroundable evaluation case is part of the set
            pass
    grounding = time.perf_counter() - start
    print(f"parse: {len(cases)} evaluation commands: NER (nlp.pipe) {len(cases) / ner:,.0f}/s, grounding "
          f"{len(cases) / grounding:,.0f}/s; grounding / NER time {grounding / ner:.2f}")  # fmt: skip


PEAK = "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, capture_output=True); "
PEAK += "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"


def bench_fit(sizes: tuple[int, ...]) -> None:
    template = (REPO / "datasets" / "demos.jsonl").read_text().splitlines()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"demos_{n}.jsonl"
            with path.open("w") as out:
                for i in range(n):
                    record = json.loads(template[i % len(template)])
                    after = record["geometry"]["target_bottom_after"]
                    after[0] += float(rng.normal(0, 0.01))
                    after[1] += float(rng.normal(0, 0.01))
                    record["id"] = f"synthetic-{i}"
                    out.write(json.dumps(record) + "\n")
            size_mb = path.stat().st_size / 1e6
            cmd = [SCENEMAN, "fit", str(path), "-o", str(Path(tmp) / "r.yaml"), "-q"]
            start = time.perf_counter()
            peak = subprocess.run(
                [sys.executable, "-c", PEAK, *cmd], capture_output=True, text=True, check=True
            )
            seconds = time.perf_counter() - start
            print(f"fit: {n:,} lines ({size_mb:.0f} MB): {seconds:.1f} s wall, peak RSS "
                  f"{int(peak.stdout) / 1024:.0f} MB")  # fmt: skip


def main() -> None:
    arg_parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arg_parser.add_argument("--quick", action="store_true", help="fewer repeats; fit at 10k lines only")
    arg_parser.add_argument(
        "--only", choices=["relations", "scaling", "fresh", "cold", "batch", "qsr", "parse", "fit"]
    )
    args = arg_parser.parse_args()
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path

    models = RelationModels.load(default_model_path())
    compile_bytecode()
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"]
    print(f"machine load average at start: {' '.join(load)}")
    start = time.perf_counter()
    parts = {
        "relations": lambda: bench_relations(models, 3 if args.quick else 5),
        "scaling": lambda: bench_scaling(models, 3),
        "fresh": lambda: bench_fresh(models),
        "cold": bench_cold,
        "batch": lambda: bench_batch(models),
        "qsr": bench_qsr,
        "parse": bench_parse,
        "fit": lambda: bench_fit((10_000,) if args.quick else (10_000, 100_000)),
    }
    aims = {}
    for name, run in parts.items():
        if args.only in (None, name):
            aims.update(run() or {})
    if aims:
        print("aims, from the figures above:")
        for what, (ratio, sense, aim) in aims.items():
            met = ratio <= aim if sense == "<=" else ratio >= aim
            print(f"  {what:<46} {ratio:6.1f}x  (aim {sense} {aim}x)  {'met' if met else 'NOT met'}")
    print(f"(benchmark wall time {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
