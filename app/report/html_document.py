"""The report as one self-contained HTML document: inline CSS, plots embedded as base64 PNG.

No external file and no script; each :class:`~robotol.app.report.blocks.Plot`
is drawn on an Agg ``Figure`` (matplotlib's object API, no pyplot, no Qt).
"""

from __future__ import annotations

import base64
import html
import io

from robotol.app.report.blocks import Heading, Paragraph, Plot, Report, Table

__all__ = ["plot_png", "render_html"]

_CSS = """
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;color:#1b1b1b;background:#f4f5f7;margin:0}
main{max-width:960px;margin:0 auto;background:#fff;padding:28px 40px 48px}
header{border-bottom:3px solid #08519c;margin-bottom:12px}
h1{font-size:26px;margin:0 0 4px}
.subtitle{color:#555;margin:0 0 10px;font-size:13px}
h2{font-size:20px;margin:30px 0 8px;border-bottom:1px solid #ccd;padding-bottom:3px;color:#08306b}
h3{font-size:15px;margin:20px 0 6px;color:#08306b}
p{line-height:1.45;font-size:14px;margin:6px 0}
p.note{color:#555;font-size:13px}
p.pass,p.fail{font-weight:bold;padding:6px 10px;border-radius:4px}
p.pass{background:#e5f5e0;border-left:5px solid #31a354}
p.fail{background:#fde0dd;border-left:5px solid #d62728}
table{border-collapse:collapse;font-size:12.5px;margin:6px 0 2px;width:auto}
th,td{padding:3px 9px;border-bottom:1px solid #e3e3e8;white-space:nowrap}
th{background:#08519c;color:#fff;font-weight:600;text-align:center}
tbody tr:nth-child(even){background:#f3f6fb}
td.r{text-align:right;font-variant-numeric:tabular-nums}
td.l{text-align:left}
td.fail{color:#b00;font-weight:bold}
.caption{font-size:12px;color:#555;margin:0 0 10px}
.scroll{overflow-x:auto}
figure{margin:12px 0}
figure img{width:100%;height:auto;border:1px solid #e3e3e8}
figcaption{font-size:12px;color:#555}
@media print{body{background:#fff}main{padding:0}h2{page-break-after:avoid}}
"""


def render_html(report: Report) -> str:
    """The report as one self-contained HTML document (inline CSS, plots as base64 PNG)."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f'<meta name="author" content="{html.escape(str(report.summary.get("author") or "RoboTol"))}">',
        '<meta name="generator" content="RoboTol">',
        f"<title>{html.escape(report.title)} — RoboTol design report</title>",
        f"<style>{_CSS}</style></head><body><main>",
        f"<header><h1>{html.escape(report.title)}</h1>"
        f'<p class="subtitle">{html.escape(report.subtitle)}</p></header>',
    ]
    for block in report.blocks:
        if isinstance(block, Heading):
            tag = "h2" if block.level == 1 else "h3"
            parts.append(f"<{tag}>{html.escape(block.text)}</{tag}>")
        elif isinstance(block, Paragraph):
            parts.append(f'<p class="{block.kind}">{html.escape(block.text)}</p>')
        elif isinstance(block, Table):
            parts.append(_html_table(block))
        elif isinstance(block, Plot):
            png = base64.b64encode(plot_png(block)).decode("ascii")
            parts.append(
                f'<figure><img alt="{html.escape(block.caption)}" '
                f'src="data:image/png;base64,{png}" style="max-width:{block.width * 96:.0f}px">'
                f"<figcaption>{html.escape(block.caption)}</figcaption></figure>")
    parts.append("</main></body></html>")
    return "\n".join(parts) + "\n"


def plot_png(plot: Plot, dpi: int = 110) -> bytes:
    """``plot`` drawn on an Agg figure of its size, as PNG bytes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(plot.width, plot.height), dpi=dpi, layout="constrained")
    plot.draw(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def _html_table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        cells = []
        for cell, align in zip(row, table.align, strict=True):
            css = align + (" fail" if cell == "FAIL" else "")
            cells.append(f'<td class="{css}">{html.escape(cell)}</td>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    caption = f'<p class="caption">{html.escape(table.caption)}</p>' if table.caption else ""
    return (f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>'
            + "".join(body) + f"</tbody></table></div>{caption}")
