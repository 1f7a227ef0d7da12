"""Accuracy-cost studies: run one scene over a set of variants, tabulate error against wall time.

    wavecouple study SCENE --vary KEY=V1,V2,... [--vary ...] [--set KEY=VALUE ...]
                     [--reference analytic|data|finest] [--metric NAME] [--out DIR]
                     [--workers N] [--scheduler ADDRESS]
    wavecouple study NAME [--vary ...]          # a study shipped in cases/studies/NAME.toml
    wavecouple study FILE.toml                  # a study file (it has a `scene` key)
    wavecouple study --list

The variants
------------
``--vary KEY=V1,V2,...`` gives one scene key (dotted, as for ``--set``) and the
values it takes; several ``--vary`` options give the cartesian product of their
lists, the first one varying slowest. Each value is a TOML value, read as
``--set`` reads one: ``400``, ``0.05``, ``"hll"`` or the bare word ``hll``,
``true``, ``[0.0, 10.0]``, ``{model = "sgn", alpha = 1.0}``. The values are
separated by the commas that lie outside braces, brackets and quotes, so an
inline table or an array is one value. The bare word ``unset`` removes the key
(write ``"unset"``, quoted, for the string itself). Shallow water against SGN::

    --vary 'farfield.dispersion=unset,{model = "sgn", alpha = 1.0}'

Setting ``farfield.cells`` or ``farfield.dx`` replaces the other (as ``--set``
does). ``--set KEY=VALUE`` and ``--unset KEY`` apply to every variant (before
the varied keys), e.g. a shorter ``duration``.

A study file (``cases/studies/*.toml``) holds the same::

    description = "..."
    scene = "dam_break_ritter"          # a shipped scene's name or a path (relative to the file)
    reference = "analytic"              # optional: analytic, data or finest
    metric = "L1_h"                     # optional
    set = {duration = 1.2}              # optional, applied to every variant
    unset = []                          # optional keys removed from every variant
    [vary]                              # key -> list of values; "unset" removes the key
    "farfield.cells" = [80, 160, 320, 640]
    "farfield.flux" = ["hll", "rusanov"]

In a study file the string ``"unset"`` in a ``vary`` list removes the key, and
a table under ``set`` is merged key by key into the scene's. ``--vary`` on the
command line replaces a study's list for that key (or adds a key); ``--set``,
``--reference`` and ``--metric`` override the study's.

Every variant is validated before anything runs: an invalid ``--vary`` (its
syntax, or a value the scene rejects) ends with exit status 2 and a message
naming the key. Exit status 1: a variant failed or the study was interrupted
(Ctrl-C: the table then holds the variants finished so far); 0: all completed.

Where they run
--------------
Each variant runs ``run_scene`` into its own run folder ``DIR/runs/<tag>/``
(``farfield.nc``, ``gauges.nc``, ``summary.json`` as ``wavecouple run`` writes
them), in a local process pool (``--workers N``, default ``os.cpu_count()``) or,
with ``--scheduler ADDRESS``, as tasks on a dask.distributed cluster (the
optional extra ``wavecouple[cluster]``; the workers need wavecouple installed
and write the run folders on their own file system, so give a shared DIR; the
table and the plot are written here). Before a variant is timed, its model is
built and stepped twice on a throwaway copy in the same process, so numba's
compilation (or cache loading) is not counted.

The error
---------
``--reference analytic`` or ``data``: the scene's ``[reference]`` figure of
each run (``summary['error']``); the primary figure depends on the reference
kind (``PRIMARY``): ``L1_h`` for ``bump``, ``ritter``, ``stoker`` (``max_h``
with ``norm = "max"``), ``max_error_over_a`` for ``solitary``,
``|phase_speed_error|`` for ``airy``, ``|runup_relative_error|`` for
``runup_synolakis``, ``max_abs_eta_minus_level`` for ``lake_at_rest``, the mean
over the gauges of ``rms_over_H`` for ``beji_battjes_1993`` and
``|relative_error|`` for ``synolakis_1987_runup``. ``--metric NAME`` picks any
numeric key of ``summary['error']`` instead (a dotted path reaches into tables,
e.g. ``gauges.WG5.rms_over_H``); the table holds its absolute value.

``--reference finest``: each run's final far-field surface eta(x) (the last
record of its ``farfield.nc``) is interpolated linearly onto the grid of the
finest variant and compared with it: L1 = sum |eta - eta_finest| dx / length,
in m. The finest variant is the one with the most cells (the last of those, if
several have as many), or the last variant when all have the same number of
cells; its own error is 0 and it is marked ``reference``.

Default: the scene's ``[reference]`` when it has one, else ``finest``.

The cost of a variant on the frontier's axis is its compute time: the wall
time of its time steps (every model and the coupling's exchange:
``wall_seconds.total - build - output`` of its summary), which does not
depend on how often it writes. The output time, the build time and the wall
time (total minus build) are reported beside it.

What it writes
--------------
``DIR/study.csv`` and ``DIR/study.nc`` (one row per variant: the tag, the
varied values as strings, status, error, compute, output, wall, build and
total seconds, the seconds in the models' own steps, steps, cells, whether
the variant is on the Pareto frontier or is the reference, its run folder),
and ``DIR/frontier.png``: error against compute time on log-log axes, each point
labelled, the Pareto frontier (no other variant is both faster and more
accurate) drawn through. The table is also printed as markdown.

The code
--------
``spec`` (the variants: parsing ``--vary``, study files, ``Study``, ensembles),
``schedule`` (running them: local processes or dask, each timed without its
compilation) and ``report`` (errors, costs, the frontier, the table, the plot,
the ensemble's spread); every name is re-exported here.
"""
from .spec import (  # noqa: F401
    ENSEMBLE_KEY,
    JITTER,
    REFERENCES,
    STUDIES_DIR,
    STUDY_KEYS,
    Study,
    StudyError,
    _check_distinct,
    _flatten,
    _slug,
    _toml,
    ensemble_study,
    format_value,
    is_study_file,
    load_study,
    parse_value,
    parse_vary,
    resolve_study,
    shipped_studies,
    split_values,
    study_from_args)
from .schedule import (  # noqa: F401
    _run_all,
    _warm_up,
    dask_client,
    prepare,
    run_study,
    run_variant)
from .report import (  # noqa: F401
    COLUMNS,
    PRIMARY,
    SIGNED,
    _cells,
    _compute_output,
    _dig,
    _fmt,
    _step_seconds,
    _steps,
    cost,
    ensemble_markdown,
    ensemble_stats,
    final_surface,
    finest_index,
    l1_against,
    markdown,
    numeric_keys,
    pareto,
    plot_frontier,
    primary_error,
    spread,
    summary_figures,
    write_csv,
    write_ensemble,
    write_netcdf)
