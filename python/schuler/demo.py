"""``schuler demo``: the main job on built-in defaults."""

from rich.console import Console


def run_demo() -> None:
    Console().print("[bold]schuler demo[/bold]")
