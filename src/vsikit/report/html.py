"""A small HTML report builder: sections of text, tables and PNG figures.

Examples
--------
>>> import tempfile, pandas as pd
>>> rep = Report("Demo")
>>> sec = rep.section("Numbers")
>>> sec.paragraph("Two rows.")
>>> sec.table(pd.DataFrame({"a": [1, 2]}))
>>> path = rep.write(tempfile.mkdtemp())
>>> path.name
'report.html'
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{border-bottom:2px solid #446}h2{margin-top:2em;color:#335}
table{border-collapse:collapse;margin:1em 0;font-size:0.9em}
td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eef}
img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}
.note{background:#fff8e0;border-left:4px solid #e0b000;padding:0.5em 1em}
"""


@dataclass
class Section:
    """One titled section; items are HTML fragments, figures are saved when written."""

    title: str
    items: list[str] = field(default_factory=list)
    figures: list[tuple[str, Figure]] = field(default_factory=list)

    def paragraph(self, text: str) -> None:
        """Add a paragraph of plain text."""
        self.items.append(f"<p>{html.escape(text)}</p>")

    def note(self, text: str) -> None:
        """Add a highlighted note (caveats, labels such as 'synthetic example')."""
        self.items.append(f'<p class="note">{html.escape(text)}</p>')

    def table(self, frame: pd.DataFrame, *, float_format: str = "{:.3g}",
              caption: str | None = None) -> None:
        """Add a table from a DataFrame."""
        body = frame.to_html(index=False, border=0,
                             float_format=lambda v: float_format.format(v))
        cap = f"<p><em>{html.escape(caption)}</em></p>" if caption else ""
        self.items.append(cap + body)

    def figure(self, fig: Figure, name: str, caption: str | None = None) -> None:
        """Add a matplotlib figure, saved as ``<name>.png`` beside the report."""
        self.figures.append((name, fig))
        cap = f"<p><em>{html.escape(caption)}</em></p>" if caption else ""
        self.items.append(f'<img src="{html.escape(name)}.png" alt="{html.escape(name)}">{cap}')


@dataclass
class Report:
    """A report made of sections, written as ``report.html`` plus PNGs in one folder."""

    title: str
    sections: list[Section] = field(default_factory=list)
    intro: str = ""

    def section(self, title: str) -> Section:
        """Start a new section and return it."""
        sec = Section(title)
        self.sections.append(sec)
        return sec

    def write(self, out_dir: str | Path) -> Path:
        """Write the HTML and every figure into ``out_dir``; return the HTML path."""
        import matplotlib.pyplot as plt

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>"
                 f"{html.escape(self.title)}</title><style>{_STYLE}</style></head><body>",
                 f"<h1>{html.escape(self.title)}</h1>"]
        if self.intro:
            parts.append(f"<p>{html.escape(self.intro)}</p>")
        if len(self.sections) > 1:
            parts.append("<ul>" + "".join(f"<li><a href='#s{i}'>{html.escape(s.title)}</a></li>"
                                          for i, s in enumerate(self.sections)) + "</ul>")
        for i, sec in enumerate(self.sections):
            parts.append(f"<h2 id='s{i}'>{html.escape(sec.title)}</h2>")
            parts.extend(sec.items)
            for name, fig in sec.figures:
                fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
                plt.close(fig)
        parts.append("</body></html>")
        path = out / "report.html"
        tmp = path.with_suffix(".html.tmp")
        tmp.write_text("\n".join(parts), encoding="utf-8")
        tmp.replace(path)
        return path
