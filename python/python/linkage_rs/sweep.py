"""Design sweeps that reach beyond one machine: grids of design files, mapped in chunks over any executor.

:func:`design_grid` builds the Cartesian product of design-file parameters as :class:`~linkage_rs.Linkage`
objects; :func:`map_designs` maps a function of a *list* of designs over chunks of them through any
``concurrent.futures``-like executor (a ``ProcessPoolExecutor``, a dask ``Client`` or its
``get_executor()``, an MPI pool, ...); :func:`evaluate_sweep` is :func:`~linkage_rs.evaluate_workspaces`
mapped that way, with the same results as the local call.

Why chunks: one design's workspace costs about a millisecond, less than shipping it to a worker and back,
so each task carries many designs, and each worker evaluates its chunk with ``evaluate_workspaces`` (in
parallel on its own threads). Designs, linkages and workspace summaries pickle, and the functions mapped
here are module-level, so they reach worker processes made by ``fork``, ``spawn`` or a cluster, as long as
``linkage_rs`` is installed there.

Threads: every worker process runs ``evaluate_workspaces`` on all its cores by default. With several
worker processes on one machine, give each fewer threads (``RAYON_NUM_THREADS`` in the workers'
environment, e.g. dask's ``LocalCluster(env={"RAYON_NUM_THREADS": "1"})``, or
``ProcessPoolExecutor(initializer=linkage_rs.set_num_threads, initargs=(1,))``).

>>> import linkage_rs as lr
>>> from linkage_rs.sweep import design_grid, evaluate_sweep
>>> base = lr.Linkage.from_file("designs/humanoid-example.toml")            # doctest: +SKIP
>>> designs = design_grid(base, {"chain[1].rod": [176, 178], "chain[2].rod": [131, 133, 135]})  # doctest: +SKIP
>>> [w.eta for w in evaluate_sweep(designs)]                                # doctest: +SKIP
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, TypeVar, Union

from ._linkage_rs import Design, Linkage, Workspace, _design_grid, evaluate_workspaces

__all__ = [
    "CHUNKS_PER_WORKER",
    "DEFAULT_CHUNK_SIZE",
    "default_chunk_size",
    "design_grid",
    "evaluate_sweep",
    "map_designs",
]

T = TypeVar("T")
R = TypeVar("R")
DesignLike = Union[Design, Linkage]

#: Designs per chunk when the executor does not say how many workers it has: ~64 ms of work per task
#: for a typical grid, well above a task's round trip (about a millisecond on a local dask cluster).
DEFAULT_CHUNK_SIZE = 64
#: Chunks per worker when the executor says how many workers it has: enough to even out uneven chunks
#: (designs that do not reach much of the grid are cheaper) without paying many round trips.
CHUNKS_PER_WORKER = 4

# The keys `evaluate_workspaces` takes besides the designs.
_WORKSPACE_KWARGS = ("range_deg", "step_deg", "joint_limit_deg", "q1_deg", "q2_deg")


# --- design_grid ---------------------------------------------------------------------------------------


def design_grid(base: Linkage | Design | Mapping[str, Any], params: Mapping[str, Iterable[Any]]) -> list[Linkage]:
    """Every combination of the values in ``params``, applied to ``base``, as validated linkages.

    ``base``: a :class:`Linkage` (its design file), a :class:`Design` (the paper's file of it) or a
    design-file dict (the keys of docs/design-file.md; not modified). ``params`` maps a *parameter path*
    to the values it takes, in the units of the design file (mm and degrees for a linkage's ``to_dict()``).
    The paths are those of the design file's free parameters (docs/design-file.md, Parameter paths), parsed
    by the same parser, plus the grid's keys:

    - ``chain[1]``, ``chain[2]`` (and ``limits.chain[i]``) number the chains from 1, as the errors do;
    - ``chain[1].crank_tip[2]``, ``joint.offset[2]``, ``workspace.q1_deg[0]`` pick a vector component, from 0;
      ``chain[1].crank_tip`` or ``workspace.q1_deg`` without one take a whole vector or range (a list);
    - ``limits.joint_deg``, ``limits.chain[i].crank_joint_deg``, ``foot_joint_deg`` also take ``"none"``;
    - ``workspace.q1_deg``, ``q2_deg``, ``step_deg``, ``n`` (``step_deg`` and ``n`` each replace the other).

    A key the file leaves out (a default ``servo_zero_deg``, a rod, a ``[workspace]``) is added, starting
    from the file's default. A path that names no such key raises ``ValueError`` naming the path and the keys
    there are; a value of the wrong kind (a list for a number, three numbers for a range) raises
    ``TypeError`` or ``ValueError`` naming the path and the value; two paths naming the same place raise
    ``ValueError``. numpy scalars and arrays are values.

    Order: the Cartesian product in the order of ``params`` with the *first key varying slowest*
    (``itertools.product`` order), so ``{"a": [1, 2], "b": [10, 20, 30]}`` gives
    ``(1, 10), (1, 20), (1, 30), (2, 10), ...``. An empty ``params`` gives ``[base]``; a path with no
    values gives ``[]``.

    Each combination is built as :meth:`Linkage.from_dict` builds its file, so every value is checked; a
    combination that is invalid or does not assemble raises :class:`LinkageError` naming its index and
    values, e.g. ``design 7 (chain[1].rod=120, chain[2].rod=131): chain[1]: does not assemble ...``. Filter
    combinations before sweeping if some are expected not to assemble.
    """
    return _design_grid(base, params)


# --- map_designs ---------------------------------------------------------------------------------------


def _worker_count(executor: Any) -> int | None:
    """How many tasks ``executor`` runs at once, if it says: ``concurrent.futures`` and loky pools
    (``_max_workers``), MPI pools (``num_workers``), dask (``Client.nthreads()``, also behind
    ``get_executor()``); else None."""
    for attr in ("_max_workers", "max_workers", "num_workers"):
        n = getattr(executor, attr, None)
        if isinstance(n, numbers.Integral) and not isinstance(n, bool) and n > 0:
            return int(n)
    for client in (executor, getattr(executor, "_client", None)):
        nthreads = getattr(client, "nthreads", None)
        if callable(nthreads):
            try:
                n = sum(int(v) for v in nthreads().values())
            except Exception:  # not a dask client after all, or no scheduler
                continue
            if n > 0:
                return n
    return None


def _check_chunk_size(chunk_size: Any) -> int | None:
    if chunk_size is None:
        return None
    if not isinstance(chunk_size, numbers.Integral) or isinstance(chunk_size, bool):
        raise TypeError(f"chunk_size must be a positive int or None, got {type(chunk_size).__name__}: {chunk_size!r}")
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive int, got {chunk_size}")
    return int(chunk_size)


def _as_list(designs: Any) -> list[Any]:
    if isinstance(designs, (str, bytes, Mapping)) or not isinstance(designs, Iterable):
        raise TypeError(f"designs must be a sequence of designs, got {type(designs).__name__}")
    return list(designs)


def default_chunk_size(n_designs: int, executor: Any) -> int:
    """Designs per chunk when none is given: about :data:`CHUNKS_PER_WORKER` chunks per worker when the
    executor tells its worker count, else :data:`DEFAULT_CHUNK_SIZE`; all designs in one chunk locally
    (``executor=None``), where ``evaluate_workspaces`` already uses every core."""
    if executor is None:
        return max(n_designs, 1)
    workers = _worker_count(executor)
    if workers is None:
        return DEFAULT_CHUNK_SIZE
    return max(1, math.ceil(n_designs / (CHUNKS_PER_WORKER * workers)))


def map_designs(
    func: Callable[[list[T]], Sequence[R]],
    designs: Iterable[T],
    executor: Any = None,
    *,
    chunk_size: int | None = None,
) -> list[R]:
    """``func`` over chunks of ``designs`` through ``executor``: one result per design, in input order.

    ``func(chunk) -> results`` takes a list of designs and returns a sequence of as many results, in the
    same order (``ValueError`` otherwise). To reach worker processes it must pickle: a module-level
    function, or a ``functools.partial`` of one.

    ``executor``: ``None`` runs here, in this thread; else anything ``concurrent.futures``-like: with
    ``.submit(fn, *args)`` returning a future with ``.result()`` (``ProcessPoolExecutor``,
    ``ThreadPoolExecutor``, a dask ``Client`` or ``client.get_executor()``, ...), or else with
    ``.map(fn, iterable)``. All chunks are submitted at once; if one fails, the ones not yet started are
    cancelled and its exception is raised.

    ``chunk_size`` (designs per task, a positive int): by default about 4 chunks per worker when the
    executor tells its worker count (``_max_workers``, ``num_workers``, a dask client's threads), else
    64; locally one chunk of everything. Chunks amortise the cost of a task (pickling, a round trip to
    the worker, a call into Rust) over many designs, while several chunks per worker still even out
    chunks of unequal cost. Give a chunk size yourself when tasks are costly to ship (a remote cluster)
    or designs unusually slow (fine grids).
    """
    if not callable(func):
        raise TypeError(f"func must be callable, got {type(func).__name__}")
    items = _as_list(designs)
    size = _check_chunk_size(chunk_size)
    if not items:
        return []
    if size is None:
        size = default_chunk_size(len(items), executor)
    chunks = [items[i : i + size] for i in range(0, len(items), size)]

    if executor is None:
        parts: Iterable[Sequence[R]] = (func(c) for c in chunks)
        return _join(parts, chunks)
    if callable(getattr(executor, "submit", None)):
        futures = [executor.submit(func, c) for c in chunks]
        try:
            return _join((f.result() for f in futures), chunks)
        except BaseException:
            for f in futures:
                try:
                    f.cancel()
                except Exception:
                    pass
            raise
    if callable(getattr(executor, "map", None)):
        return _join(executor.map(func, chunks), chunks)
    raise TypeError(
        f"executor must have .submit(fn, *args) or .map(fn, iterable) (a concurrent.futures.Executor), "
        f"got {type(executor).__name__}"
    )


def _join(parts: Iterable[Sequence[R]], chunks: list[list[Any]]) -> list[R]:
    out: list[R] = []
    for k, (part, chunk) in enumerate(zip(parts, chunks)):
        part = list(part)
        if len(part) != len(chunk):
            raise ValueError(f"func returned {len(part)} results for chunk {k} of {len(chunk)} designs")
        out.extend(part)
    return out


# --- evaluate_sweep ------------------------------------------------------------------------------------


def _evaluate_chunk(chunk: list[DesignLike], kwargs: dict[str, Any]) -> list[Workspace]:
    """``evaluate_workspaces(chunk, **kwargs)``: each design on its own grid, so a chunk needs no anchor."""
    return evaluate_workspaces(chunk, **kwargs)


def evaluate_sweep(
    designs: Iterable[DesignLike],
    executor: Any = None,
    *,
    chunk_size: int | None = None,
    **workspace_kwargs: Any,
) -> list[Workspace]:
    """Workspace summaries of many designs, in chunks through ``executor``: the same as
    ``linkage_rs.evaluate_workspaces(designs, **workspace_kwargs)`` here, one :class:`Workspace` per
    design (no maps), in input order.

    ``designs``: a sequence of :class:`Design` or :class:`Linkage`. ``workspace_kwargs``: those of
    ``evaluate_workspaces`` (``range_deg``, ``step_deg``, ``joint_limit_deg``, ``q1_deg``, ``q2_deg``);
    the ones not given come, as there, from each design's own file (else the paper's), whatever chunk
    it lands in. ``executor`` and ``chunk_size``: as
    :func:`map_designs`. Errors of the model raise :class:`LinkageError` from the worker.
    """
    unknown = sorted(set(workspace_kwargs) - set(_WORKSPACE_KWARGS))
    if unknown:
        raise TypeError(
            f"evaluate_sweep() got unexpected keyword argument(s) {', '.join(map(repr, unknown))}; "
            f"workspace arguments are {', '.join(_WORKSPACE_KWARGS)}"
        )
    items = _as_list(designs)
    for i, d in enumerate(items):
        if not isinstance(d, (Design, Linkage)):
            raise TypeError(f"designs[{i}] must be a linkage_rs.Design or linkage_rs.Linkage, got {type(d).__name__}")
    size = _check_chunk_size(chunk_size)
    kwargs = {k: v for k, v in workspace_kwargs.items() if v is not None}
    if not items:
        return evaluate_workspaces([], **kwargs)  # checks the arguments as the local call does

    if size is None:
        size = default_chunk_size(len(items), executor)
    chunks = [items[i : i + size] for i in range(0, len(items), size)]
    # One task per chunk: the workers get plain module-level calls.
    jobs = [(c, kwargs) for c in chunks]
    results = map_designs(_run_job, jobs, executor, chunk_size=1)
    return _join(results, chunks)


def _run_job(jobs: list[tuple[list[DesignLike], dict[str, Any]]]) -> list[list[Workspace]]:
    """Worker side of :func:`evaluate_sweep`: each job is one chunk with its arguments."""
    return [_evaluate_chunk(chunk, kwargs) for chunk, kwargs in jobs]
