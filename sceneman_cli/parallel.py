"""Where a command's independent tasks run: in this process, in local worker processes (``--jobs``), or on a
dask.distributed cluster (``--scheduler``).

A task is a joblib ``delayed`` call, ``(function, args, kwargs)``, that carries everything it depends on,
its seed included, so where it runs does not change what it returns; :func:`run_tasks` hands the results
back in task order (or as they finish, for a caller that sorts them), so that a run on a cluster writes
what a local run writes. A task that reads files (a ``place --batch`` block reads its scenes) reads them
by absolute path, so the cluster's workers must see them at the same paths (a shared file system).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Iterator

from sceneman_cli.errors import InputError, JobFailed

# Local worker processes: more than 4 per CPU only adds memory and start-up time.
MAX_JOBS = 4 * (os.cpu_count() or 1)

CONNECT_TIMEOUT = 10.0  # seconds to reach the scheduler before giving up
INSTALL_HINT = "pip install 'sceneman[distributed]'"
SCHEDULER_HELP = (
    "Run the work on the dask.distributed cluster whose scheduler is at ADDRESS, e.g. tcp://host:8786 "
    "(as `dask scheduler` prints it), instead of --jobs local processes; the output is the same. Needs "
    f"`{INSTALL_HINT}` here and the same sceneman on the cluster."
)
# The transports dask.distributed speaks; a port is 1 to 65535.
_ADDRESS = re.compile(r"^(?:tcp|tls|ws|wss|ucx|inproc)://[^\s/:]+(?::(\d{1,5}))?(?:/[^\s]*)?$")


def check_workers(jobs: int, scheduler: str | None = None) -> None:
    """One-line errors for a ``--jobs`` beyond :data:`MAX_JOBS` or a ``--scheduler`` that is no address,
    before any work starts."""
    if not 1 <= jobs <= MAX_JOBS:
        raise InputError(f"--jobs: must be within 1 to {MAX_JOBS} (4 x the CPUs; got {jobs})")
    if scheduler is not None:
        check_scheduler(scheduler)


def check_scheduler(address: str) -> None:
    """A one-line error unless ``address`` reads ``PROTOCOL://HOST[:PORT]`` (e.g. ``tcp://host:8786``)."""
    match = _ADDRESS.match(address)
    if match is None or (match.group(1) is not None and not 1 <= int(match.group(1)) <= 65535):
        raise InputError(
            f"--scheduler: expected a dask scheduler address such as tcp://host:8786 (got {address!r})"
        )


def run_tasks(tasks: Iterable, jobs: int = 1, scheduler: str | None = None, ordered: bool = True) -> Iterator:
    """The tasks' results, in task order (``ordered=False``: as they finish).

    ``scheduler`` (an address) sends them to a dask.distributed cluster, whose workers decide how many run
    at once; otherwise ``jobs`` local processes run them (1: this process, one after the other).
    """
    if scheduler is None:
        from joblib import Parallel

        yield from Parallel(n_jobs=jobs, return_as="generator" if ordered else "generator_unordered")(tasks)
        return
    yield from _on_cluster(list(tasks), scheduler, ordered)


class OncePerProcess:
    """A factory called at most once in each process for one run: tasks of that run that need a costly
    object (the NER model) share it on a worker that runs several of them.

    Pickled to a worker, it keeps the token drawn when it was made, which names the run; a process holds
    one run's object at a time, so that a long-lived worker does not pile them up.
    """

    _built: tuple[str, object] | None = None  # (token, object) of this process

    def __init__(self, factory: Callable[[], object]):
        import uuid

        self.factory = factory
        self.token = uuid.uuid4().hex

    def __call__(self) -> object:
        built = OncePerProcess._built
        if built is None or built[0] != self.token:
            built = OncePerProcess._built = (self.token, self.factory())
        return built[1]


def _call(function, args, kwargs):
    return function(*args, **kwargs)


def _on_cluster(tasks: list, address: str, ordered: bool) -> Iterator:
    from concurrent.futures import CancelledError

    check_scheduler(address)
    try:
        from distributed import Client, KilledWorker, as_completed
        from distributed.comm import CommClosedError
    except ImportError:
        raise InputError(
            f"--scheduler needs dask.distributed, which is not installed: {INSTALL_HINT}"
        ) from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InputError(
            f"--scheduler: cannot reach a dask scheduler at {address} ({_first_line(exc)})"
        ) from None
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except TimeoutError:
            raise InputError(
                f"--scheduler: the dask scheduler at {address} has no worker after {CONNECT_TIMEOUT:g} s "
                "(start one with `dask worker ADDRESS`)"
            ) from None
        _check_cluster_runs_sceneman(client, address)
        # pure=False: two equal tasks are two runs, never one shared result
        futures = [
            client.submit(_call, function, args, kwargs, pure=False) for function, args, kwargs in tasks
        ]
        for future in futures if ordered else as_completed(futures, loop=client.loop):
            # a task's own exception is raised as in a local run; losing the cluster is one line
            try:
                result = future.result()
            except (CancelledError, KilledWorker, CommClosedError) as exc:
                raise JobFailed(
                    f"--scheduler {address}: the cluster lost the work ({_first_line(exc)})"
                ) from None
            yield result
    finally:
        client.close()


def _sceneman_version() -> str:
    from sceneman_cli import __version__

    return __version__


def _check_cluster_runs_sceneman(client, address: str) -> None:
    """A one-line error unless a worker (and the scheduler, which unpickles the tasks) can run this
    sceneman's tasks: the same version must be installed where the cluster runs."""
    from sceneman_cli import __version__

    try:
        theirs = client.submit(_sceneman_version, pure=False).result(timeout=CONNECT_TIMEOUT)
    except Exception as exc:  # whatever the cluster's environment raised: say what to install
        raise InputError(
            f"--scheduler {address}: the cluster cannot run sceneman's tasks ({_first_line(exc)}); install "
            f"sceneman {__version__} where the scheduler and the workers run"
        ) from None
    if theirs != __version__:
        raise InputError(f"--scheduler {address}: the workers run sceneman {theirs}, this is {__version__}")


def _first_line(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc).strip() else type(exc).__name__
