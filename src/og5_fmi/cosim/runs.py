"""One entry for every engine: :func:`run_loop` runs a :class:`~og5_fmi.cosim.spec.ClosedLoop`
on the FMU, batch or monolithic engine; :func:`run_loops` runs many, each on its own (the
study's candidates and draws, the closed-loop sweep and ``og5 cosim`` go through it).

On ``"auto"`` the batch engine (:func:`og5_fmi.cosim.batch.run_batch`, every run equal to
the FMU engine's run of the same loop) is used where a C compiler is available and the FMU
options are the defaults, else the FMU engine run by run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from og5_fmi.codegen.batch import batch_library
from og5_fmi.cosim.batch import check_batch_options, run_batch
from og5_fmi.cosim.master import run_fmu_loop
from og5_fmi.cosim.monolithic import run_monolithic
from og5_fmi.cosim.result import CosimError, CosimResult
from og5_fmi.cosim.spec import ENGINES, ClosedLoop, FmuOptions
from og5_fmi.errors import Og5Error

__all__ = ["run_loop", "run_loops"]


def _engine(engine: str, options: FmuOptions, count: int) -> str:
    """The engine ``engine`` names, ``"auto"`` resolved."""
    if engine not in ENGINES:
        raise Og5Error(f"engine must be one of {', '.join(map(repr, ENGINES))}, got "
                       f"{engine!r}")
    if engine == "batch":
        check_batch_options(options)
    if engine != "auto":
        return engine
    return ("batch" if count and options.batch_equivalent and batch_library() is not None
            else "fmu")


def run_loop(loop: ClosedLoop, engine: str = "fmu", *, fmu: FmuOptions | None = None,
             progress: Callable[[int, int], None] | None = None) -> CosimResult:
    """Run one closed loop.

    Parameters
    ----------
    loop : ClosedLoop
        The system and the case.
    engine : {"fmu", "batch", "monolithic", "auto"}
        ``fmu``: the master over the mechanism FMU (:func:`~og5_fmi.cosim.run_cosim`);
        ``batch``: the loop in generated C (needs a C compiler); ``monolithic``: the exact
        ODE reference (:func:`~og5_fmi.cosim.run_monolithic`: the coupling settings,
        ``divergence_limit`` and ``fmu`` do not apply); ``auto``: batch where it gives the
        FMU engine's run, else fmu.
    fmu : FmuOptions, optional
        The FMU engine's options (default: the native mechanism FMU, the reference from the
        trajectory object, the in-process drives, compiled when possible).
    progress : callable, optional
        ``progress(k, n)`` every 100 steps (FMU engine).

    Returns
    -------
    CosimResult

    Raises
    ------
    CosimError
        The loop diverged or its mechanism refused the inputs (``.partial`` the rows done).
    Og5Error
        An unknown engine or options the engine cannot honour.
    """
    options = fmu or FmuOptions()
    chosen = _engine(engine, options, 1)
    if chosen == "monolithic":
        return run_monolithic(loop.trajectory, loop.machine, loop.motors, loop.dt,
                              loop.catalog, loop.tunings, loop.screw, f_tool=loop.f_tool)
    if chosen == "batch":
        (out,) = run_batch([loop], threads=1)
        if isinstance(out, CosimError):
            raise out
        return out
    return run_fmu_loop(loop, options, progress)


def run_loops(loops: Sequence[ClosedLoop], engine: str = "auto", *,
              fmu: FmuOptions | None = None,
              threads: int | None = None) -> list[CosimResult | CosimError]:
    """Run every closed loop of ``loops``, each on its own.

    Parameters
    ----------
    loops : sequence of ClosedLoop
    engine : {"auto", "fmu", "batch", "monolithic"}
        As :func:`run_loop` (default ``auto``: the batch engine when a C compiler is
        available).
    fmu : FmuOptions, optional
        The FMU engine's options.
    threads : int, optional
        Threads of the batch engine (default the CPU count; 1 in worker processes that
        already share the cores).

    Returns
    -------
    list of CosimResult or CosimError
        In ``loops`` order: the run's result, or the error that stopped it (``.variable``
        the joint of a divergence, ``.time``, ``.partial``); one failing run does not stop
        the others. Each entry equals ``run_loop(loop, "fmu", fmu=fmu)`` (or what it
        raised).
    """
    options = fmu or FmuOptions()
    chosen = _engine(engine, options, len(loops))
    if chosen == "batch":
        return run_batch(list(loops), threads=threads)
    out: list[CosimResult | CosimError] = []
    for loop in loops:
        try:
            out.append(run_loop(loop, chosen, fmu=options))
        except CosimError as exc:
            out.append(exc)
    return out
