"""Analyses of run folders and models that the validation records and the slow tests share.

``coupled``: the coupled scenes' figures (reflection at the interface, the
flagship's runup and ledger, Hansen & Svendsen's wave height and setup);
``sph_open``: the SPH open boundaries' figures (uniform channel, bumps,
pulses); ``sph_tank``: the still tank and the dam break. Each function runs
or reads what it needs and returns its figures as a dict; the command-line
wrappers in ``benchmarks/`` print them.
"""


def run_parallel(fn, args, workers=2):
    """[fn(*a) for a in args], ``workers`` processes at a time, one numba thread each (spawned).

    ``fn`` must be a module-level function (it is pickled by name).
    """
    import concurrent.futures as cf
    import multiprocessing as mp
    import os
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        return list(pool.map(_call, [(fn, tuple(a)) for a in args]))


def _call(job):
    fn, a = job
    return fn(*a)
