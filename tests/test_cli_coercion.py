"""Command-line values: the plain conversion (`sceneman_cli/cli/coercion.py`) gives exactly what typer's
pydantic adapters give, value or error, for every parameter of every command; a command imports only its
own modules, and a plain `sceneman qsr` neither typer nor another command's module (nor starts BLAS
threads or the cycle collector)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import typer
from typer._click import Context
from typer._coercion import build_runtime_param

from sceneman_cli.cli import COMMAND_MODULES, app
from sceneman_cli.cli.coercion import PlainRuntimeParam, use_plain_coercion

from .conftest import REPO

ROOT = typer.main.get_command(app)
WORDS = ["x", "", "-", " 5 ", "007", "1_000", "12", "-3", "-0", "0", "4294967295", "4294967296", "1e3",
         "2.5", ".5", "5.", "-1.5e-3", "inf", "nan", "abc", "99999999999999999999", "1e400", "tsv", "TSV",
         "jsonl", "refuse", "a4", "a b", "0x10"]  # fmt: skip


def every_parameter(command, path=()):
    for name, sub in getattr(command, "commands", {}).items():
        yield from every_parameter(sub, (*path, name))
    for param in command.get_params(Context(command, info_name="sceneman")):
        if getattr(param, "type_descriptor", None) is not None:
            yield " ".join(path), command, param


def outcome(runtime, value, param, ctx):
    try:
        result = runtime.coerce(value, param=param, ctx=ctx)
    except Exception as exc:
        return "error", type(exc).__name__, str(exc)
    return (
        "value",
        type(result),
        repr(result),
        [type(item) for item in result] if isinstance(result, list) else None,
    )


def test_plain_conversion_gives_what_typers_adapters_give(tmp_path):
    existing = tmp_path / "file.txt"
    existing.write_text("x")
    words = [*WORDS, str(existing), str(tmp_path), str(tmp_path / "missing.json")]
    checked = 0
    for where, command, param in every_parameter(ROOT):
        ctx = Context(command, info_name=where or "sceneman")
        descriptor = param.type_descriptor
        plain = PlainRuntimeParam(
            parameter_info=descriptor.parameter_info, annotation=descriptor.annotation, descriptor=descriptor
        )
        adapter = build_runtime_param(descriptor)
        multiple = param.multiple or param.nargs == -1
        values = [(w,) if multiple else w for w in words] + [param.default]
        if multiple:
            values += [tuple(words[:3]), (words[6], words[7]), ()]
        for value in values:
            assert outcome(plain, value, param, ctx) == outcome(adapter, value, param, ctx), (
                where,
                param.name,
            )
            checked += 1
    assert checked > 5000


def test_every_parameter_gets_the_plain_conversion():
    ctx = Context(ROOT, info_name="sceneman")
    use_plain_coercion(ROOT, ctx)
    kinds = {type(param._runtime_param) for _, _, param in every_parameter(ROOT)}
    assert kinds == {PlainRuntimeParam}


def test_each_command_is_registered_by_its_modules():
    assert sorted(COMMAND_MODULES) == sorted(ROOT.commands)
    for name, command in ROOT.commands.items():
        callbacks = [command.callback] + [sub.callback for sub in getattr(command, "commands", {}).values()]
        modules = {c.__module__ for c in callbacks if c is not None}
        if getattr(command, "commands", None):  # a group: its callback is typer's own
            modules = {m for m in modules if m.startswith("sceneman_cli.")}
        assert modules and all(
            m.removeprefix("sceneman_cli.cli.").split(".")[0] in COMMAND_MODULES[name] for m in modules
        ), (name, modules)


QSR_PROBE = """
import gc, os, sys
sys.argv = ["sceneman", "qsr", sys.argv[1], "-c", "tpcc", "-c", "rcc8", sys.argv[3], "-o", sys.argv[2]]
from sceneman_cli.cli import main
try:
    main()
except SystemExit as exc:
    assert not exc.code, exc.code
commands = sorted(m for m in sys.modules if m.startswith("sceneman_cli.cli.") and m.count(".") == 2)
threads = len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else 1
print(" ".join(commands), "typer" in sys.modules, "pydantic" in sys.modules, threads, gc.isenabled())
"""


@pytest.mark.parametrize(
    ("format_option", "modules", "through_typer"),
    [
        ("--format=tsv", ["qsr_plain", "reporting"], "False"),  # read plainly: no typer at all
        ("-ftsv", ["_app", "coercion", "options", "qsr", "qsr_plain", "reporting"], "True"),
    ],
)
def test_qsr_imports_no_other_command_nor_pydantic_nor_starts_blas_threads_or_the_collector(
    tmp_path, format_option, modules, through_typer
):
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    trace, output = str(REPO / "examples" / "trace.csv"), str(tmp_path / "out.tsv")
    out = subprocess.run(
        [sys.executable, "-c", QSR_PROBE, trace, output, format_option],
        capture_output=True,
        text=True,
        env=env,
    )
    assert out.returncode == 0, out.stderr
    *loaded, typer_loaded, pydantic_loaded, threads, collecting = out.stdout.split()
    assert [m.removeprefix("sceneman_cli.cli.") for m in loaded] == modules
    assert (typer_loaded, pydantic_loaded, threads, collecting) == (through_typer, "False", "1", "False")
    assert (tmp_path / "out.tsv").read_text().startswith("t\tobjects\tcalculus\trelation\n1\t")


def run(entry: str, *args: str) -> subprocess.CompletedProcess:
    code = f"import sys; sys.argv = ['sceneman', *sys.argv[1:]]; import sceneman_cli.cli as cli; {entry}"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_the_group_help_lists_every_command_and_a_command_help_is_unchanged():
    listed = run("cli.main()", "--help").stdout
    assert all(f" {name} " in listed for name in COMMAND_MODULES)
    assert run("cli.main()", "qsr", "--help").stdout == run("cli.app()", "qsr", "--help").stdout
