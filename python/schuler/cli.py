"""The ``schuler`` command line. Commands call the library; no navigation math lives here."""

from __future__ import annotations

import click

from schuler import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="schuler")
def main() -> None:
    """schuler: a software inertial navigation system."""


@main.command()
def demo() -> None:
    """Run the built-in demonstration on default settings."""
    from schuler.demo import run_demo

    run_demo()


if __name__ == "__main__":
    main()
