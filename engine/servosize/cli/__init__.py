"""Command-line interface: ``servosize run | template | motor | catalog | batch | watch | demo``.

Each command lives in its own module with a ``register(app)`` function; heavy imports
happen inside the commands so that ``servosize --help`` stays fast.
"""

from __future__ import annotations

import typer

from servosize.cli import batch_cmd, catalog_cmd, motor_cmd, run_cmd

app = typer.Typer(
    name="servosize",
    help="Size servo-axes (motor, gearbox, inverter) from intake workbooks.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for _module in (run_cmd, motor_cmd, catalog_cmd, batch_cmd):
    _module.register(app)


@app.command("version")
def version() -> None:
    """Print the engine version."""
    from servosize import __version__

    typer.echo(__version__)


def main() -> None:
    """Console-script entry point.

    After a ``servosize run`` (one workbook, then exit) the process's objects are frozen for
    the interpreter's shutdown (``import_policy.freeze_for_exit``, issue 16): its final
    garbage collections then skip them. The command, its output and exit code are unchanged.
    """
    try:
        app()
    finally:
        from servosize.import_policy import freeze_for_exit

        freeze_for_exit()
