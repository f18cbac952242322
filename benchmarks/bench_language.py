"""Benchmarks of the language pipeline; prints figures and ratios (run with `make bench`).

* NER inference: commands/s with ``nlp.pipe`` next to one ``nlp(text)`` call per command;
* ``sceneman place --batch``: queries/s in one process next to one CLI invocation per query;
* training: time to the dev-F1 plateau, from the shipped model's ``training.json``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENEMAN = str(Path(sys.executable).with_name("sceneman"))
CASES = REPO / "datasets" / "language_eval" / "cases.jsonl"


def bench_ner() -> None:
    from sceneman_cli.language.ner import load_ner

    nlp = load_ner()
    texts = [
        json.loads(line)["text"]
        for line in (REPO / "datasets" / "commands" / "dev.jsonl").read_text().splitlines()
    ]
    list(nlp.pipe(texts[:50]))
    start = time.perf_counter()
    list(nlp.pipe(texts, batch_size=256))
    piped = len(texts) / (time.perf_counter() - start)
    start = time.perf_counter()
    for text in texts[:300]:
        nlp(text)
    single = 300 / (time.perf_counter() - start)
    print(f"NER: nlp.pipe {piped:,.0f} commands/s, one nlp() call each {single:,.0f} commands/s "
          f"(ratio {piped / single:.1f}) on {len(texts)} dev commands")  # fmt: skip


def bench_batch() -> None:
    cases = [json.loads(line) for line in CASES.read_text().splitlines()]
    with tempfile.TemporaryDirectory() as tmp:
        batch = Path(tmp) / "queries.jsonl"
        queries = [{"scene": str(CASES.parent / c["scene"]), "command": c["command"]} for c in cases[:40]]
        batch.write_text("".join(json.dumps(q) + "\n" for q in queries))
        start = time.perf_counter()
        subprocess.run([SCENEMAN, "place", "--batch", str(batch), "--samples", "300"], capture_output=True)
        batched = len(queries) / (time.perf_counter() - start)
    start = time.perf_counter()
    for q in queries[:5]:
        subprocess.run([SCENEMAN, "place", q["scene"], q["command"], "--samples", "300"], capture_output=True)
    separate = 5 / (time.perf_counter() - start)
    print(f"place --batch: {batched:.1f} queries/s in one process, {separate:.2f} queries/s as separate")
    print(f"     invocations (ratio {batched / separate:.0f}; K = 300, {len(queries)} hand-written commands)")


def bench_training() -> None:
    history = json.loads((REPO / "datasets" / "ner" / "training.json").read_text())
    epochs = history["epochs"]
    best = history["best_epoch"]
    to_best = sum(e["seconds"] for e in epochs[:best])
    total = sum(e["seconds"] for e in epochs)
    f1 = ", ".join(f"{100 * e['f1']:.1f}" for e in epochs)
    print(f"train-ner: dev F1 per epoch {f1}; plateau (best) at epoch {best} after {to_best:.0f} s; "
          f"{total:.0f} s in all with early stopping (6,000 training commands, 2 cores)")  # fmt: skip


if __name__ == "__main__":
    bench_ner()
    bench_batch()
    bench_training()
