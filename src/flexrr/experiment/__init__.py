"""Experiments (thesis Ch. 7 and §8.5) as resumable campaigns whose rows go to a SQLite database.

A *campaign* is a list of *jobs*, one per (case, configuration); each job
runs in a worker process under a hard wall-time limit and returns one row of
the ``runs`` table. The stages, one module each:

* :mod:`~flexrr.experiment.cases` — the suites of each campaign (which
  cases, which configurations, which budgets), as :class:`~flexrr.experiment.cases.Job` lists;
* :mod:`~flexrr.experiment.jobs` — what one job does (supervise a noisy
  execution, call ReCon once, repair with kernels), returning its row;
* :mod:`~flexrr.experiment.row` — that row, typed (:class:`~flexrr.experiment.row.RunRow`,
  its outcome enum and one stats type per campaign), JSON only at the pipe and the store;
* :mod:`~flexrr.experiment.worker` — the worker process (JSON lines on
  stdin/stdout) and how one job is run in one under a hard limit;
* :mod:`~flexrr.experiment.runner` — local worker processes, killed and
  replaced when a job overruns;
* :mod:`~flexrr.experiment.dask_runner` — the same jobs on a Dask cluster;
* :mod:`~flexrr.experiment.store` — the database (schema, resume);
* :mod:`~flexrr.experiment.campaign` — one campaign end to end and its summary
  (:mod:`~flexrr.experiment.tables`: a summary's tables).

``flexrr bench CAMPAIGN`` (:mod:`flexrr.cli.bench_cmd`) is the command line.
"""
