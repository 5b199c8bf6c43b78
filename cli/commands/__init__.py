"""The ``ballbot`` subcommands, one module each (``ballbot.cli.app`` assembles them).

Each command module has ``add_parser(subparsers)``, which registers its subcommand with its flags
and ``func=run``, and ``run(args) -> int``, which returns the exit status or raises
:class:`~ballbot.cli.commands.common.UsageError`.

- ``common``: what several commands share: ``UsageError``/``EXIT_USAGE``, the number types for
  argparse, ``load_params``, the ``--jobs``/``--scheduler`` checks and pool.
- ``simulate``: ``ballbot simulate``, one closed-loop scenario on either engine (its parser;
  ``_simulate`` its run).

A command module imports at its top only what its parser needs (``ballbot COMMAND --help``
loads no MuJoCo, scipy, matplotlib or Rerun: tests/test_cli.py); what the command runs, it
imports in ``run``.
- ``mjcf``: ``ballbot mjcf``, export the MJCF twin for a parameter set.
- ``render``: ``ballbot render``, offscreen pictures of the shipped scenes.
- ``accuracy``: ``ballbot accuracy``, the twin under integrator × time step × option set.
- ``validate``: ``ballbot validate``, the staged cross-checks and the report.
- ``sweep``: ``ballbot sweep``, the amplitude x period grids.
- ``bench``: ``ballbot bench``, performance on this machine.
- ``view``: ``ballbot view``, open a saved ``.rrd`` in the Rerun viewer.
- ``rrd``: ``ballbot rrd``, saved trajectories to one Rerun recording.
"""
