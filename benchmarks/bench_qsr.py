"""`sceneman qsr` against QSRlib 0.4.1 (../shared/peers/qsrlib_py3) side by side in one run.

* in-process: relations per CPU second of each calculus (codes and their labels) on a random 3-object box
  trace, next to QSRlib's request on a shorter trace of the same kind (QSRlib is slow), and their ratio;
* end to end: one `sceneman qsr` process computing tpcc, rcc8 and cardir on a 20,000-state CSV trace
  (360,000 relations, CLI start, parsing and TSV output included) against QSRlib's in-process request for
  the same three calculi on the same trace; the two outputs are compared relation by relation.

Run with `make bench-qsr`. The machine may be shared: the ratios, measured in one run, are what to read.
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
QSRLIB = REPO / ".." / "shared" / "peers" / "qsrlib_py3" / "src"
SCENEMAN = str(Path(sys.executable).with_name("sceneman"))
CALCULI = ["tpcc", "rcc8", "cardir", "ra", "argd"]
THRESHOLDS = {"close": 10, "near": 20, "far": 30, "veryfar": 40}


def random_csv(n_steps: int, seed: int = 0) -> str:
    """A trace like QSRlib's data2: 3 objects, integer centres in 0..50, integer box sizes 3..6."""
    rng = np.random.default_rng(seed)
    xy = rng.integers(0, 51, (n_steps, 3, 2))
    size = rng.integers(3, 7, (n_steps, 3, 2))
    header = ",".join(f"o{k},x{k},y{k},w{k},l{k}" for k in (1, 2, 3))
    rows = [
        ",".join(
            f"o{k + 1},{float(xy[t, k, 0])},{float(xy[t, k, 1])},{size[t, k, 0]},{size[t, k, 1]}"
            for k in range(3)
        )
        for t in range(n_steps)
    ]
    return header + "\n" + "\n".join(rows) + "\n"


def qsrlib_world(trace):
    from qsrlib_io.world_trace import Object_State, World_Trace

    world = World_Trace()
    for k, name in enumerate(trace.names):
        world.add_object_state_series(
            [
                Object_State(
                    name=name,
                    timestamp=t + 1,
                    x=trace.x[t, k],
                    y=trace.y[t, k],
                    xsize=trace.xsize[t, k],
                    ysize=trace.ysize[t, k],
                )  # fmt: skip
                for t in range(trace.n_steps)
            ]
        )
    return world


def qsrlib_request(world, which):
    from qsrlib.qsrlib import QSRlib, QSRlib_Request_Message

    dynamic = {"argd": {"qsr_relations_and_values": THRESHOLDS}}
    message = QSRlib_Request_Message(which_qsr=which, input_data=world, dynamic_args=dynamic)
    return QSRlib().request_qsrs(req_msg=message).qsrs


def best_of(fn, repeat: int) -> float:
    """Least CPU time of ``repeat`` calls: on a machine shared with other jobs, wall time also counts the
    time the process waited for a core (both sides are single-threaded, so on an idle machine they agree)."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def main() -> None:
    from bench_core import compile_bytecode  # run as a script: benchmarks/ is on the path

    compile_bytecode()
    sys.path.insert(0, str(QSRLIB))
    warnings.simplefilter("ignore", SyntaxWarning)
    from sceneman_cli.context.traces import trace_from_csv
    from sceneman_cli.qsr import compute, get_calculus

    big = trace_from_csv(random_csv(20_000), "bench")
    small = trace_from_csv(random_csv(3_000), "bench")
    world_small = qsrlib_world(small)
    print(
        "in-process relations per CPU second (best of 7 for sceneman, of 3 for QSRlib; QSRlib on 3,000 "
        "states, sceneman on 20,000)"
    )
    print(f"{'calculus':10s} {'relations':>10s} {'sceneman/s':>12s} {'QSRlib/s':>10s} {'ratio':>7s}")
    for name in CALCULI:
        engine = get_calculus(name, **({"thresholds": THRESHOLDS} if name == "argd" else {}))
        n_ours = compute(big, engine).codes.size
        ours = best_of(lambda engine=engine: compute(big, engine).labels(), 7)
        n_theirs = compute(small, engine).codes.size
        theirs = best_of(lambda name=name: qsrlib_request(world_small, name), 3)
        rate_ours, rate_theirs = n_ours / ours, n_theirs / theirs
        print(
            f"{name:10s} {n_ours:10d} {rate_ours:12.3g} {rate_theirs:10.3g} {rate_ours / rate_theirs:6.0f}x"
        )

    with tempfile.TemporaryDirectory() as tmp:
        csv_path, out_path = Path(tmp) / "trace.csv", Path(tmp) / "out.tsv"
        csv_path.write_text(random_csv(20_000))
        cmd = [SCENEMAN, "qsr", str(csv_path), "-c", "tpcc", "-c", "rcc8", "-c", "cardir", "--format", "tsv",
               "-o", str(out_path)]  # fmt: skip
        times, cpu_times = [], []
        for _ in range(3):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run(cmd, check=True)
            times.append(time.perf_counter() - start)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu_times.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        cli, cli_cpu = statistics.median(times), statistics.median(cpu_times)
        world = qsrlib_world(big)
        start, start_cpu = time.perf_counter(), time.process_time()
        theirs = qsrlib_request(world, ["tpcc", "rcc8", "cardir"])
        qsrlib_s, qsrlib_cpu = time.perf_counter() - start, time.process_time() - start_cpu
        rows = out_path.read_text().splitlines()[1:]
        agree = sum(
            theirs.trace[float(t)].qsrs[objects.replace(" ", ",")].qsr[calculus] == relation
            for t, objects, calculus, relation in (row.split("\t") for row in rows)
        )
    print(f"\nend to end, {len(rows):,} relations (tpcc + rcc8 + cardir on 20,000 states)")
    print("  (wall time, and CPU time, which a machine shared with other jobs inflates less)")
    print(
        f"  sceneman qsr (one process, CLI start and TSV output included, median of 3): {cli:.2f} s, "
        f"cpu {cli_cpu:.2f} s"
    )
    print(
        f"  QSRlib in-process request (World_Trace already built):  {qsrlib_s:.2f} s, cpu {qsrlib_cpu:.2f} s"
    )
    print(
        f"  ratio: {qsrlib_s / cli:.1f}x wall, {qsrlib_cpu / cli_cpu:.1f}x cpu; "
        f"relations that agree: {agree:,} of {len(rows):,}"
    )


if __name__ == "__main__":
    main()
