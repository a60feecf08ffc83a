"""Experiments that judge the paper's claims on the simulated hand.

* :mod:`~tactile_cli.experiment.claim`: with and without local curvatures on equal terms
  (paired runs, matched turning speed, Table I's protocol in both orders), on the sweep
  machinery; ``tactile experiment claim``;
* :mod:`~tactile_cli.experiment.report`: its table and verdicts;
* :mod:`~tactile_cli.experiment.scoring`: Table I's figures of a run, per mode, over chosen segments;
* :mod:`~tactile_cli.experiment.table1`: Table I as printed;
* :mod:`~tactile_cli.experiment.calibrate`: the fit of the ``sdh2`` profile's unknowns to
  Table I's without-curvatures statistics (``python -m tactile_cli.experiment.calibrate``);
* :mod:`~tactile_cli.experiment.acceptance`: Table I's protocol on the twin, the acceptance figures.

Nothing here is imported by the package's other modules.
"""
