"""`sceneman context ...`: import KTH desks, fit and apply the context models, run the paper's experiments."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from sceneman_cli.cli._app import reports_errors, sub_app
from sceneman_cli.cli.options import Jobs, Json, Model, Output, Plot, Quiet, Scheduler, Seed

context_app = sub_app(
    "context", "Scene context: correct an unreliable object classifier from how desks are arranged."
)

DATA_HELP = "KTH-3D-TOTAL XML folder, or a JSONL of desk scenes (`sceneman context import`)."
MAX_GRID_VALUES = 101  # values of --pa or --tp: every percent from 0 to 100


# The choices below are the context package's (tests/test_cli_contract.py checks that they agree).
class Predicates(str, Enum):
    """QSR predicate combinations (``context.features.COMBINATIONS``)."""

    T = "T"
    TD = "TD"
    TDR = "TDR"
    TDRC = "TDRC"


class Method(str, Enum):
    sm = "sm"
    qsr = "qsr"


class Fusion(str, Enum):
    """``context.experiment.FUSIONS``."""

    calibrated = "calibrated"
    paper = "paper"


class Protocol(str, Enum):
    """``context.experiment.PROTOCOLS``."""

    loof = "loof"
    stf = "stf"


class Search(str, Enum):
    """``context.qualitative.SEARCHES``."""

    local = "local"
    restarts = "restarts"


def _meshes(desks) -> tuple[Path, ...]:
    """The mesh files the desks' objects were measured from (also inputs, never to be overwritten)."""
    return tuple(sorted({path for desk in desks for path in desk.meshes}))


def _data_files(data: Path) -> tuple[Path, ...]:
    """Every file a command reads from DATA: the desk XMLs of a folder, or the file itself."""
    from sceneman_cli.context.kth import desk_files

    return tuple(desk_files(data)) if data.is_dir() else (data,)


@context_app.command("import")
@reports_errors
def import_cli(
    xml_dir: Path = typer.Argument(..., help="Folder of KTH-3D-TOTAL desk XML files."),
    output: Output("JSONL file to write, one scene a line ('-': stdout).") = ...,
    quiet: Quiet = False,
) -> None:
    """Read every desk XML into the scene format, one scene per line, sorted by person, date, time of day.

    Corrupt boxes are skipped with a warning (see docs/context.md); the class is the object's name.

    \b
    Example:
      sceneman context import path/to/kth/xml -o desks.jsonl
    """

    from sceneman_cli.cli._app import info, warn
    from sceneman_cli.context.kth import desk_files, read_desk_folder
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path, emit

    if not xml_dir.is_dir():
        raise InputError(f"{xml_dir}: not a folder of desk XML files")
    check_output_path(output, tuple(desk_files(xml_dir)))  # never one of the desk files it reads
    check_output_format(output, (".jsonl",), "JSONL (a scene a line)")
    scenes = read_desk_folder(xml_dir, lambda text: warn(text, quiet))
    emit(scenes, "jsonl", output)
    n_objects = sum(len(scene["objects"]) for scene in scenes)
    info(f"{len(scenes)} scenes, {n_objects} objects -> {output}", quiet)


def _grid(values: list[float], option: str) -> list[float]:
    """The values of a repeated --pa or --tp: finite, and at most one per percent."""
    import math

    from sceneman_cli.errors import InputError

    if len(values) > MAX_GRID_VALUES:
        raise InputError(f"{option}: {len(values)} values, at most {MAX_GRID_VALUES}")
    for value in values:
        if not math.isfinite(value):
            raise InputError(f"{option}: {value:g} is not a finite number")
    return values


def _load(data: Path, quiet: bool):
    from sceneman_cli.cli._app import warn
    from sceneman_cli.context.desks import load_desks

    return load_desks(data, lambda text: warn(text, quiet))


@context_app.command("fit")
@reports_errors
def fit_cli(
    data: Path = typer.Argument(..., help=DATA_HELP),
    output: Output("Context model file to write (JSON).") = ...,
    relations: Predicates = typer.Option(Predicates.TDRC, "--relations", help="QSR predicates."),
    seed: Seed = 0,
    detector_accuracy: float = typer.Option(
        75.0,
        "--detector-accuracy",
        help="Accuracy (%) of the detector the calibrated fusion's weights are fitted for.",
    ),
    quiet: Quiet = False,
) -> None:
    """Fit the metric model (SM) and the qualitative model (QSR) on labelled desk scenes.

    Also fits the calibrated fusion's weights and final temperature: on groups of desks held out in turn
    (or blocks of scenes of a single desk), for a detector of --detector-accuracy. --seed starts the
    mixtures and k-means.

    \b
    Example:
      sceneman context fit desks.jsonl -o context_model.json
    """
    import math

    from sceneman_cli.cli._app import info, warn
    from sceneman_cli.context.experiment import Calibration, check_dataset, chronological
    from sceneman_cli.context.fusion import scene_log_density
    from sceneman_cli.context.metric import MetricContextModel
    from sceneman_cli.context.modelfile import fusion_section, save_models
    from sceneman_cli.context.qualitative import QualitativeContextModel
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import check_output_format, check_output_path

    if not (math.isfinite(detector_accuracy) and 0 <= detector_accuracy <= 100):
        raise InputError(f"--detector-accuracy: must be within [0, 100] (got {detector_accuracy:g})")
    check_output_path(output, _data_files(data), stdout=False)
    check_output_format(output, (".json",), "a context model (JSON)")
    desks = _load(data, quiet)
    check_output_path(output, _data_files(data) + _meshes(desks))
    classes = check_dataset(desks, [])
    qualitative = QualitativeContextModel(relations=relations.value, random_state=seed)
    metric = MetricContextModel(random_state=seed).fit(desks, classes)
    qualitative.fit(desks, classes)
    provenance = {
        "data": str(data),
        "scenes": len(desks),
        "objects": sum(d.n_objects for d in desks),
        "seed": seed,
    }
    calibration = Calibration(chronological(desks), classes, [detector_accuracy], seed, "restarts")
    least_likely = min(scene_log_density(metric, desk) for desk in desks)
    fusion = (
        fusion_section(calibration, detector_accuracy / 100, least_likely) if calibration.weights else None
    )
    if fusion is None:
        warn("one scene leaves nothing to fit the calibrated fusion on: `label` needs --fusion paper", quiet)
    save_models(output, metric, qualitative, provenance, fusion)
    if not metric.object_models_:
        warn(
            f"no class has the {metric.min_samples} examples a mixture needs: SM falls back to its shared "
            "background mixture for every class (give it more scenes)",
            quiet,
        )
    info(
        f"{len(desks)} scenes, {len(classes)} classes: {len(metric.object_models_)} class and "
        f"{len(metric.pair_models_)} class-pair mixtures; distance boundaries "
        f"{', '.join(f'{b:.3f}' for b in qualitative.distance_boundaries_)} m -> {output}",
        quiet,
    )


@context_app.command("label")
@reports_errors
def label_cli(
    scene: str = typer.Argument(
        ...,
        help="Scene JSON whose objects carry a detector's \"classes\": {class: probability} ('-': stdin).",
    ),
    model: Model("Context model written by `sceneman context fit`.") = ...,
    method: Method = typer.Option(
        Method.sm, "--method", help="sm (metric model) or qsr (qualitative model)."
    ),
    fusion: Fusion = typer.Option(
        Fusion.calibrated,
        "--fusion",
        help="calibrated (weights fitted by `context fit` on held-out desks) or paper (the paper's "
        "products).",
    ),
    min_confidence: float = typer.Option(
        0.5,
        "--min-confidence",
        help="An object is renamed only when its fused label has at least this probability (0 to 1).",
    ),
    output: Output("Scene JSON to write (default or '-': stdout).") = None,
    seed: Seed = 0,
    quiet: Quiet = False,
) -> None:
    """Relabel a scene's objects from context: each gets the fused posterior, and its most probable class
    as name when that class is confident enough.

    Objects without "classes" get a uniform prior (context alone decides); the table is left alone. A scene
    most of whose objects are of classes the model never saw (by name and by their classes) is refused.
    --seed starts the QSR search's restarts.

    \b
    Example:
      sceneman context label detected.json --model context_model.json -o labelled.json
    """
    import numpy as np

    from sceneman_cli.cli._app import info, warn
    from sceneman_cli.context.desks import SUPPORT_NAMES, check_label_size, desk_from_scene
    from sceneman_cli.context.fusion import (
        UNLIKELY_MARGIN,
        calibrated_posterior,
        refuse_out_of_domain,
        scene_log_density,
    )
    from sceneman_cli.context.modelfile import load_fusion, load_models
    from sceneman_cli.context.perception import confidences_from_detector, log_confidences
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import (
        check_output_format,
        check_output_path,
        display_name,
        emit,
    )
    from sceneman_cli.scene import load_scene

    if not 0 <= min_confidence <= 1:
        raise InputError(f"--min-confidence: must be within [0, 1] (got {min_confidence:g})")
    to_stdout = output is None or str(output) == "-"
    if not to_stdout:
        check_output_path(output, (scene, model))  # type: ignore[arg-type]
        check_output_format(output, (".json",), "a scene JSON")  # type: ignore[arg-type]
    metric, qualitative = load_models(model, random_state=seed)
    weights = load_fusion(model, len(metric.classes_)) if fusion is Fusion.calibrated else None
    if fusion is Fusion.calibrated and weights is None:
        raise InputError(f"{model}: holds no calibrated fusion (fitted from one scene); use --fusion paper")
    loaded = load_scene(scene, check_meshes=False)
    source = display_name(scene)
    desk = desk_from_scene(loaded, source)
    if not to_stdout and desk.meshes:
        check_output_path(output, (scene, model, *desk.meshes))  # type: ignore[arg-type]
    if desk.n_objects == 0:
        raise InputError(f"{source}: no object to label (only the table)")
    classes = metric.classes_
    refuse_out_of_domain(desk, classes, source)
    check_label_size(desk, len(classes), source)
    confidences = confidences_from_detector(desk.confidences, classes, source, desk.ids)
    unlikely = False
    if weights is not None:
        density = scene_log_density(metric, desk)
        unlikely = density < weights["least_likely_scene"] - UNLIKELY_MARGIN
        if unlikely:
            warn(
                f"{source}: the scene is far less likely under the context model than any training scene "
                f"({density:.1f} nats an object against {weights['least_likely_scene']:.1f}): names kept, "
                "posteriors written",
                quiet,
            )
    if weights is None:
        chosen_model = metric if method is Method.sm else qualitative
        posterior = chosen_model.label(desk, log_confidences(confidences))[1]
    else:
        posterior = calibrated_posterior(metric, qualitative, method.value, desk, confidences, weights)
    labels = posterior.argmax(axis=1)
    result = loaded.model_dump(mode="json")
    by_id = {oid: k for k, oid in enumerate(desk.ids)}
    unsure = []
    for obj in result["objects"]:
        if obj["name"].lower() in SUPPORT_NAMES:
            continue
        k = by_id[obj["id"]]
        if posterior[k, labels[k]] >= min_confidence and not unlikely:
            obj["name"] = classes[labels[k]]
        else:
            unsure.append(obj["id"])
        ranked = np.argsort(-posterior[k])
        obj["posterior"] = {
            classes[c]: round(float(posterior[k, c]), 6) for c in ranked if posterior[k, c] >= 1e-6
        }
    emit(result, "scene", output)
    if unsure and not unlikely:
        shown = ", ".join(unsure[:5]) + (", ..." if len(unsure) > 5 else "")
        warn(
            f"{len(unsure)} objects kept their names: no class reaches --min-confidence {min_confidence:g} "
            f"({shown})",
            quiet,
        )
    renamed = [] if unlikely else [k for k in range(desk.n_objects) if desk.ids[k] not in unsure]
    changed = sum(1 for k in renamed if desk.classes[k] != classes[labels[k]])
    by = f"{method.value.upper()} ({fusion.value})"
    info(f"{desk.n_objects} objects labelled by {by}, {changed} names changed", quiet)


@context_app.command("experiment")
@reports_errors
def experiment_cli(
    data: Path = typer.Argument(..., help=DATA_HELP),
    protocol: list[Protocol] = typer.Option(
        [Protocol.loof], "--protocol", help="Protocol (repeat for both)."
    ),
    pa: list[float] = typer.Option(
        [0, 25, 50, 75, 100], "--pa", help="A perception accuracy, % (0 to 100; repeat for several)."
    ),
    tp: list[float] = typer.Option(
        [10, 60, 100], "--tp", help="A share of the training set used, % (repeat for several)."
    ),
    folds: int = typer.Option(4, "--folds", help="LOOF folds (each leaves out 30 % of the desks)."),
    seed: Seed = 0,
    search: Search = typer.Option(
        Search.restarts, "--search", help="QSR labelling search: local (paper's) or restarts."
    ),
    fusion: list[Fusion] = typer.Option(
        [Fusion.calibrated],
        "--fusion",
        help="calibrated (context weights fitted on held-out training desks) or paper (the paper's "
        "products); repeat for both.",
    ),
    jobs: Jobs = 2,
    scheduler: Scheduler = None,
    output: Output("results.csv to write.") = ...,
    plot: Plot("Also draw Fig. 2/3-like panels to this PNG.") = None,
    reliability: Path | None = typer.Option(
        None, "--reliability", help="Also draw a reliability diagram per model to this PNG."
    ),
    json_report: Json = False,
    quiet: Quiet = False,
) -> None:
    """Reproduce the paper's experiments: relabel simulated perception with SM, T, TD, TDR and TDRC.

    results.csv: a row per (protocol, fusion, model, pa, tp, fold) with accuracy and the expected
    calibration error (ECE) of the fused posterior; LOOF folds are numbered, STF folds named by desk. The
    mean over folds is printed as a table on stderr (with --json, as {"output", "rows", "tasks",
    "summary"} on stdout). --seed draws the foldings, the simulated perception and the model fits.

    \b
    Example:
      sceneman context experiment desks.jsonl --protocol loof --pa 0 --pa 50 --pa 100 -o results.csv
    """
    from sceneman_cli.cli._app import info, progress, warn
    from sceneman_cli.context.experiment import (
        FUSIONS,
        plan_experiment,
        results_csv,
        run_experiment,
        summary,
        summary_table,
    )
    from sceneman_cli.fileio import check_output_format, check_output_path, check_png_path, write_atomic
    from sceneman_cli.parallel import check_workers

    check_workers(jobs, scheduler)
    inputs = _data_files(data)
    check_output_path(output, inputs, stdout=False)
    check_output_format(output, (".csv",), "CSV")
    pictures = [p for p in (plot, reliability) if p is not None]
    for picture in pictures:
        check_png_path(picture, (*inputs, output, *(p for p in pictures if p is not picture)))
    pas, tps = _grid(pa, "--pa"), _grid(tp, "--tp")
    desks = _load(data, quiet)
    check_output_path(output, inputs + _meshes(desks))
    for picture in pictures:
        check_png_path(picture, (*inputs, *_meshes(desks), output))
    fusions = tuple(f for f in FUSIONS if f in {chosen.value for chosen in fusion})
    protocols = list(dict.fromkeys(chosen.value for chosen in protocol))
    tasks = plan_experiment(desks, protocols, pas, tps, folds, seed, search.value, fusions)
    with progress("folds", len(tasks), quiet) as step:
        rows = run_experiment(
            tasks, jobs, step, on_warning=lambda text: warn(text, quiet), scheduler=scheduler
        )
    write_atomic(output, results_csv(rows))
    if plot is not None:
        from sceneman_cli.context.plotting import plot_results

        plot_results(rows, plot)
    if reliability is not None:
        from sceneman_cli.context.plotting import plot_reliability

        plot_reliability(rows, reliability)
    records = summary(rows)
    if json_report:
        from sceneman_cli.fileio import emit

        document = {"output": str(output), "rows": len(rows), "tasks": len(tasks), "summary": records}
        emit(document)
        return
    for line in summary_table(records).splitlines():
        info(line, quiet)
    info(f"{len(rows)} rows from {len(tasks)} fold x TP tasks -> {output}", quiet)
