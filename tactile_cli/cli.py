"""The ``tactile`` command line: thin click commands over the library.

Units at this boundary are the paper's (mm, degrees, N); everything below is SI.
Exit status: 0 success, 1 bad data, 2 usage error, 130 interrupted.
"""

from __future__ import annotations

import click

from . import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tactile")
def cli() -> None:
    """In-hand manipulation with tactile sensing on a Schunk SDH2 (Montaño & Suárez, Algorithm 1).

    \b
    Example:
      tactile simulate --object ellipse
    """


def main() -> None:
    cli(prog_name="tactile")
