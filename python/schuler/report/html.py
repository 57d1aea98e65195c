"""One self-contained HTML report: headings, paragraphs, tables and PNG figures embedded as
base64 data URIs (no external files, opens offline). Every report states what made it: the
software version, the date (UTC, ISO 8601) and the command line (:func:`provenance`)."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from schuler._provenance import provenance

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 1000px; margin: 2em auto; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; } figcaption { font-size: 0.85em; color: #555; }
img { max-width: 100%; } .ok { color: #070; } .fail { color: #b00; font-weight: bold; }
.note { font-size: 0.9em; color: #444; }
"""


@dataclass
class Report:
    """An HTML report built piece by piece; :meth:`write` saves one file."""

    title: str
    parts: list[str] = field(default_factory=list)
    #: What made the report (see :func:`provenance`), shown under the title and as <meta> tags.
    meta: dict[str, str] = field(default_factory=provenance)

    def heading(self, text: str) -> None:
        self.parts.append(f"<h2>{html.escape(text)}</h2>")

    def paragraph(self, text: str, *, css: str = "") -> None:
        cls = f' class="{css}"' if css else ""
        self.parts.append(f"<p{cls}>{html.escape(text)}</p>")

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]], *, caption: str | None = None) -> None:
        cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
        head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
        self.parts.append(f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")

    def figure(self, png: bytes, caption: str, *, alt: str | None = None) -> None:
        data = base64.b64encode(png).decode("ascii")
        self.parts.append(
            f'<figure><img alt="{html.escape(alt or caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )

    def render(self) -> str:
        metas = "".join(f'<meta name="{html.escape(k)}" content="{html.escape(v)}">' for k, v in self.meta.items())
        m = self.meta
        stamp = (f'<p class="note">schuler {html.escape(m.get("schuler.version", "?"))} · '
                 f'{html.escape(m.get("schuler.created", "?"))} · <code>{html.escape(m.get("schuler.command", ""))}</code></p>')  # fmt: skip
        return (
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f'<meta name="generator" content="schuler {html.escape(m.get("schuler.version", ""))}">{metas}'
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1>{stamp}" + "\n".join(self.parts) + "</body></html>\n"
        )

    def write(self, path: str | Path) -> Path:
        p = Path(path)
        p.write_text(self.render(), encoding="utf-8")
        return p
