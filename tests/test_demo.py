"""`schuler demo`: the quick configuration runs, prints the tables and writes one valid,
self-contained HTML report with the plots embedded as PNG."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser
from pathlib import Path

from click.testing import CliRunner

from schuler.cli import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class _Collect(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.images: list[str] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        if tag == "img":
            self.images.append(dict(attrs).get("src") or "")


def test_quick_demo_writes_a_self_contained_html_report(tmp_path: Path) -> None:
    out = tmp_path / "report.html"
    result = CliRunner().invoke(main, ["demo", "--quick", "--out", str(out)], terminal_width=200)
    assert result.exit_code == 0, result.output
    assert "FAIL" not in result.output
    # issue 3 §6: the figure-8 navigation error table with ideal sensors
    flat = " ".join(result.output.split())  # rich wraps titles at the console width
    assert "Figure-8 with ideal sensors" in flat and "horizontal position" in flat
    assert "CEP rates" in flat and "Allan" in flat
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    parser = _Collect()
    parser.feed(text)
    parser.close()
    # ground track, CEP-rate bars, error growth x 2 trajectories, Allan gyro + accel
    assert len(parser.images) == 6
    for src in parser.images:
        m = re.fullmatch(r"data:image/png;base64,([A-Za-z0-9+/=]+)", src)
        assert m, src[:60]
        assert base64.b64decode(m.group(1)).startswith(PNG_MAGIC)
    assert parser.tags.count("table") >= 4
    assert "src=\"http" not in text and "<script" not in text  # nothing external
    for word in ("table3.2-high", "table3.2-medium", "table3.2-low", "stationary", "figure-8", "nmi/h"):
        assert word in text


def test_demo_without_report_prints_only_the_tables(tmp_path: Path) -> None:
    out = tmp_path / "none.html"
    result = CliRunner().invoke(main, ["demo", "--quick", "--no-report", "--out", str(out)], terminal_width=200)
    assert result.exit_code == 0, result.output
    assert "Figure-8 with ideal sensors" in " ".join(result.output.split())
    assert not out.exists()
