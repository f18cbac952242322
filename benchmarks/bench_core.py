"""Benchmarks of the core pipeline; prints figures and ratios (run with `make bench`).

* place in-process, K = 1000, on a shipped 13-object scene with boxes, cylinders and meshes: median time
  next to the floor of drawing and scoring the same K candidates with no feasibility check at all;
* `sceneman --help` wall time next to `python -c "import typer"`, and a cold `sceneman place`;
* fit on 10,000 synthetic demonstrations: the distribution alone, and `sceneman fit` on a JSONL file.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SCENE = REPO / "datasets" / "scenes" / "kitchen_01.json"
SCENEMAN = str(Path(sys.executable).with_name("sceneman"))
REQUESTS = [
    ("left", "apple_tea", ["mint_tea"]),
    ("on_top", "apple_tea", ["mint_tea"]),
    ("behind", "mug", ["milk"]),
    ("between", "apple_tea", ["milk", "orange_juice"]),
    ("among", "tuna_can", ["rusk", "sugar_box", "coffee_can"]),
    ("closer_to", "bowl", ["apple_tea"]),
    ("other_side", "sponge", ["mug"]),
]


def compile_bytecode() -> None:
    """Compile the package's modules to bytecode, as installing it does: the CLI timed here then starts as
    an installed one (with PYTHONDONTWRITEBYTECODE set and no up-to-date cache, every run would compile
    each module it imports from source, about 2 ms a module)."""
    import compileall

    import sceneman_cli

    compileall.compile_dir(Path(sceneman_cli.__file__).parent, quiet=1)


def median_time(fn, repeat: int) -> float:
    times = []
    for i in range(repeat):
        start = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def wall(cmd: list[str], repeat: int = 5, **kwargs) -> float:
    """Median wall time of running ``cmd`` (``kwargs`` go to ``subprocess.run``)."""
    return median_time(lambda _: subprocess.run(cmd, capture_output=True, check=True, **kwargs), repeat)


def bench_request(scene, models, relation: str, target: str, refs: list[str]) -> tuple[float, ...]:
    """(place s, candidates checked, place --check-all s, floor s) for one request."""
    from sceneman_cli.placement.placer import place
    from sceneman_cli.relations.frames import RelationFrame
    from sceneman_cli.scene.geometry import aabb_of, bottom_centroid, reference_aabb

    dist = models.get(relation)
    target_bottom = bottom_centroid(scene, scene.get(target))
    target_box = aabb_of(scene, scene.get(target))
    frame = RelationFrame.build(
        models.frame(relation), reference_aabb(scene, refs), target_bottom, target_box.size
    )

    def floor(seed: int) -> None:
        coords = dist.sample(1000, np.random.default_rng(seed))
        dist.logpdf(coords)
        frame.to_cartesian(coords)

    fast = median_time(lambda s: place(scene, relation, target, refs, models, samples=1000, seed=s), 15)
    full = median_time(lambda s: place(scene, relation, target, refs, models, seed=s, check_all=True), 3)
    checked = place(scene, relation, target, refs, models, samples=1000, seed=0).counts()["checked"]
    return fast, checked, full, median_time(floor, 41)


def bench_place() -> None:
    from sceneman_cli.placement.placer import place
    from sceneman_cli.relations.modelfile import RelationModels, default_model_path
    from sceneman_cli.scene import load_scene

    scene = load_scene(SCENE)
    models = RelationModels.load(default_model_path())
    kinds = ", ".join(sorted({o.geometry.type for o in scene.objects}))
    print(f"place, K = 1000, {SCENE.name}: {len(scene.objects)} objects ({kinds})")
    start = time.perf_counter()
    place(scene, *REQUESTS[0], models, samples=1000, seed=0)
    first = 1000 * (time.perf_counter() - start)
    print(f"  first call in a fresh process (builds meshes, BVHs, ray indexes): {first:.1f} ms")
    print(f"  {'relation':<12}{'place ms':>10}{'checked':>9}{'check-all ms':>14}{'floor ms':>10}{'ratio':>8}")
    ratios = []
    for relation, target, refs in REQUESTS:
        fast, checked, full, base = bench_request(scene, models, relation, target, refs)
        ratios.append(fast / base)
        row = f"{1000 * fast:>10.1f}{checked:>9}{1000 * full:>14.1f}{1000 * base:>10.2f}{fast / base:>8.1f}"
        print(f"  {relation:<12}{row}")
    print(f"  median ratio place / floor: {statistics.median(ratios):.1f} (aim <= 10)")


def bench_cli() -> None:
    typer_import = wall([sys.executable, "-c", "import typer"])
    help_time = wall([SCENEMAN, "--help"])
    help_ms, typer_ms = 1000 * help_time, 1000 * typer_import
    ratio = help_ms / typer_ms
    print(f"CLI: `sceneman --help` {help_ms:.0f} ms, `import typer` {typer_ms:.0f} ms, ratio {ratio:.2f}")
    cmd = [SCENEMAN, "place", str(SCENE), "-r", "left", "-t", "apple_tea", "--ref", "mint_tea"]
    print(f"CLI: cold `sceneman place` (K = 1000) {1000 * wall(cmd, 3):.0f} ms wall")


def bench_fit() -> None:
    from sceneman_cli.collection.dataset import read_dataset
    from sceneman_cli.relations.cylindrical import CylindricalDistribution

    rng = np.random.default_rng(0)
    coords = np.column_stack(
        [rng.normal(3, 0.5, 10_000), rng.vonmises(np.pi, 10, 10_000), rng.normal(0, 0.05, 10_000)]
    )
    fit_time = median_time(lambda _: CylindricalDistribution().fit(coords), 5)
    print(f"fit: CylindricalDistribution.fit on 10,000 samples {1000 * fit_time:.1f} ms")
    template = read_dataset(REPO / "datasets" / "demos.jsonl")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "synthetic.jsonl"
        lines = []
        for i in range(10_000):
            record = template[i % len(template)].model_copy(deep=True)
            after = np.asarray(record.geometry.target_bottom_after) + [*rng.normal(0, 0.01, 2), 0.0]
            record.geometry.target_bottom_after = tuple(float(v) for v in after)
            record.id = f"synthetic-{i}"
            lines.append(record.model_dump_json())
        path.write_text("\n".join(lines) + "\n")
        cli_time = wall([SCENEMAN, "fit", str(path), "-o", str(Path(tmp) / "r.yaml"), "-q"], 3)
    print(f"fit: `sceneman fit` on a 10,000-line JSONL dataset (12 relations) {1000 * cli_time:.0f} ms wall")


if __name__ == "__main__":
    bench_place()
    bench_cli()
    bench_fit()
