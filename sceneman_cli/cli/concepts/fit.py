"""`sceneman concepts fit`: learn spatial concepts from steps with the Gibbs sampler."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from sceneman_cli.cli._app import progress, reports_errors, stderr_console, warn
from sceneman_cli.cli.concepts._app import concepts_app
from sceneman_cli.cli.options import Json, Output, Plot, Quiet, Seed
from sceneman_cli.concepts.limits import (
    MAX_CHAINS,
    MAX_CONCEPTS,
    MAX_ITERATIONS,
    MAX_NU0,
    MAX_OBJECT_WEIGHT,
    MAX_SPLIT_MERGE,
    PRIOR_RANGE,
)

PRIORS = f"{PRIOR_RANGE[0]:g} to {PRIOR_RANGE[1]:g}"


# The choices below are concepts.model's (tests/test_cli_contract.py checks that they agree).
class Variant(str, Enum):
    default = "default"
    paper = "paper"


class Modality(str, Enum):
    """``concepts.model.MODALITIES``."""

    position = "position"
    objects = "objects"
    words = "words"


class Init(str, Enum):
    """``concepts.model.INITS``."""

    positions = "positions"
    random = "random"


@concepts_app.command("fit")
@reports_errors
def fit_cli(
    steps_file: str = typer.Argument(..., metavar="STEPS", help="Step file (JSONL, '-' for stdin)."),
    output: Output("Model file to write (.npz).") = ...,
    assignments: Path | None = typer.Option(None, "--assignments", help="Write t,concept per step (CSV)."),
    n_concepts: int = typer.Option(
        50, "--concepts", "-L", min=1, max=MAX_CONCEPTS, help="Truncation level L of the stick."
    ),
    iterations: int = typer.Option(100, "--iterations", min=1, max=MAX_ITERATIONS, help="Gibbs sweeps."),
    seed: Seed = 0,
    alpha: float = typer.Option(0.1, help=f"Dirichlet prior over objects ({PRIORS})."),
    beta: float = typer.Option(0.1, help=f"Dirichlet prior over words ({PRIORS})."),
    gamma: float | None = typer.Option(
        None, help=f"Stick-breaking concentration ({PRIORS}); default 1, the paper's 10 with --variant paper."
    ),
    kappa0: float | None = typer.Option(
        None,
        help=f"NIW: prior strength of the mean ({PRIORS}); default 0.1, the paper's 1 with --variant paper.",
    ),
    nu0: float = typer.Option(15.0, help=f"NIW: degrees of freedom (> 3, at most {MAX_NU0:g})."),
    psi0: float = typer.Option(
        0.05, help=f"NIW: scale matrix diag(psi0), m^2 ({PRIORS}); the default model scales its (x, y) block."
    ),
    chains: int | None = typer.Option(
        None,
        "--chains",
        min=1,
        max=MAX_CHAINS,
        help="Chains; the highest log joint is kept (default 4; paper 1).",
    ),
    place_spread: float | None = typer.Option(
        None,
        help="Prior spread of a place as a share of the steps' spread (default 0.25; 0: psi0 everywhere).",
    ),
    heading_spread: float | None = typer.Option(
        None,
        help="Prior heading spread of a place as a multiple of the local one (default 1.4; 0: psi0).",
    ),
    split_merge: int | None = typer.Option(
        None,
        "--split-merge",
        min=0,
        max=MAX_SPLIT_MERGE,
        help="Split-merge proposals per sweep (default 0).",
    ),
    max_bag_weight: float | None = typer.Option(
        None,
        help="A step's objects count as at most this many observations (default 1; 0: no cap).",
    ),
    depth_weighting: bool = typer.Option(
        True, help="Weight detections by depth (eq. 11, D = 4, zeta = 0.7)."
    ),
    object_weight: float = typer.Option(
        1.0, help=f"Multiply every object count (0 ignores objects; at most {MAX_OBJECT_WEIGHT:g})."
    ),
    modalities: list[Modality] = typer.Option(
        list(Modality), "--modality", help="A modality to learn from (repeat for several; baselines)."
    ),
    init: Init = typer.Option(Init.positions, help="Sampler start: positions (seeded Voronoi) or random."),
    variant: Variant = typer.Option(
        Variant.default,
        "--variant",
        help="default (background words, data-scaled prior) or paper (eq. 1-15).",
    ),
    plot: Plot("Also draw the map of concepts to this PNG.") = None,
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Learn spatial concepts from STEPS with a blocked Gibbs sampler over all steps at once.

    The paper's model (eq. 1-15), with words said everywhere explained by a background distribution
    shared by all concepts and a position prior scaled to the steps' spread; --variant paper learns the
    paper's model with its hyperparameters.

    Prints the log joint every 10 sweeps and a table of the largest concepts on stderr (with --json,
    {"output", "concepts", "log_joint"} on stdout instead).

    \b
    Example:
      sceneman concepts fit train.jsonl -o concepts.npz --assignments train.csv
    """
    from sceneman_cli.concepts.model import SpatialConcepts
    from sceneman_cli.concepts.steps import parse_steps
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import (
        check_output_format,
        check_output_path,
        check_png_path,
        display_name,
        read_text,
    )

    check_output_path(output, (steps_file,), stdout=False)
    check_output_format(output, (".npz",), "a concepts model (binary)")
    if assignments is not None:
        if str(assignments) == "-":
            raise InputError("--assignments -: the assignments are written to a CSV file; give a file name")
        check_output_path(assignments, (steps_file, output), stdout=False)
        check_output_format(assignments, (".csv",), "CSV")
    if plot is not None:
        check_png_path(plot, tuple(p for p in (steps_file, output, assignments) if p is not None))
    from sceneman_cli.concepts.model import PAPER

    preset = dict(PAPER) if variant is Variant.paper else {}
    for key, value in (
        ("gamma", gamma),
        ("kappa0", kappa0),
        ("place_spread", place_spread),
        ("heading_spread", heading_spread),
        ("max_bag_weight", max_bag_weight),
        ("n_chains", chains),
        ("split_merge", split_merge),
    ):
        if value is not None:
            preset[key] = value
    model = SpatialConcepts(
        **preset, n_concepts=n_concepts, alpha=alpha, beta=beta, nu0=nu0, psi0=psi0,
        n_iter=iterations, depth_weighting=depth_weighting, object_weight=object_weight,
        modalities=tuple(dict.fromkeys(m.value for m in modalities)), init=init.value, random_state=seed,
    )  # fmt: skip
    model.check_params()
    text = read_text(steps_file)
    steps = parse_steps(text, display_name(steps_file))
    data = model.arrays(steps)
    for problem in input_warnings(data, n_concepts):
        warn(problem, quiet)
    console = stderr_console()
    with progress("Gibbs sweeps", iterations * model.n_chains, quiet) as advance:

        def report(sweep: int, log_joint: float) -> None:
            advance()
            if not (quiet or json_report) and (sweep % 10 == 0 or sweep == 1):
                console.print(f"sweep {sweep:>4}  log joint {log_joint:14.2f}")

        model.fit(data, on_sweep=report)
    model.save(output, provenance=provenance(steps_file, text, len(steps)))
    if assignments is not None:
        from sceneman_cli.fileio import write_atomic

        rows = "".join(f"{t},{c}\n" for t, c in zip(model.steps_t_, model.assignments_, strict=True))
        write_atomic(assignments, "t,concept\n" + rows)
    if plot is not None:
        from sceneman_cli.concepts.plotting import plot_concepts

        plot_concepts(model, plot, positions=data.position, assignments=model.assignments_)
    if json_report:
        from sceneman_cli.fileio import emit

        document = {
            "output": str(output),
            "concepts": concept_rows(model, top=len(model.weights_)),
            "log_joint": float(model.log_joint_[-1]),
        }
        emit(document)
    elif not quiet:
        console.print(concept_table(model, f"{len(model.weights_)} concepts from {display_name(steps_file)}"))


def input_warnings(data, n_concepts: int) -> list[str]:
    """Documented behaviours of odd but valid inputs."""
    out = []
    phrases = {p for p in data.phrases if p}
    places = {p for p in data.places if p}
    if not phrases:
        out.append("no step has words: the concepts tie positions and objects only, and `name`, `what` "
                   "and `where --word` will refuse this model")  # fmt: skip
    if data.objects.nnz == 0:
        out.append("no step has objects: the concepts tie positions and words only")
    for kind, found in (("place names", phrases), ("true places", places)):
        if len(found) > n_concepts:
            out.append(f"L = {n_concepts} is smaller than the {len(found)} distinct {kind}: "
                       "several of them must share a concept")  # fmt: skip
    return out


def provenance(steps_file: str, text: str, n_steps: int) -> dict:
    """Where the model comes from; the hash is of the bytes that were read (UTF-8 round-trips exactly)."""
    import hashlib

    from sceneman_cli import __version__

    record = {"steps": n_steps, "source": steps_file, "sceneman": __version__}
    if steps_file != "-":
        record["sha256"] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return record


def concept_rows(model, top: int) -> list[dict]:
    """The ``top`` largest concepts: steps, mean pose and spread, most likely place word and objects."""
    import numpy as np

    from sceneman_cli.concepts.queries import pose_of

    by_concept = model.phrases_by_concept() if model.phrases_ else None
    rows = []
    for k in np.argsort(-model.counts_, kind="stable")[:top]:
        pose = pose_of(model, k)
        heard = by_concept is not None and model.word_totals_[k] > 0
        rows.append(
            {
                "concept": int(k),
                "steps": int(model.counts_[k]),
                **{key: float(pose[key]) for key in ("x", "y", "theta", "sd_x", "sd_y")},
                "place_word": model.phrases_[int(np.argmax(by_concept[k]))] if heard else None,
                "objects": [model.labels_[i] for i in np.argsort(-model.object_probs_[k])[:3]],
            }
        )
    return rows


def concept_table(model, title: str, top: int = 15):
    import math

    from rich.table import Table

    table = Table(title=title)
    for column in [
        "concept",
        "steps",
        "x",
        "y",
        "theta deg",
        "sd x",
        "sd y",
        "top place word",
        "top objects",
    ]:
        table.add_column(column, justify="left" if column.startswith("top") else "right")
    for row in concept_rows(model, top):
        table.add_row(
            str(row["concept"]), str(row["steps"]), f"{row['x']:.2f}", f"{row['y']:.2f}",
            f"{math.degrees(row['theta']):.0f}", f"{row['sd_x']:.2f}", f"{row['sd_y']:.2f}",
            row["place_word"] or "-", ", ".join(row["objects"]) or "-",
        )  # fmt: skip
    return table
