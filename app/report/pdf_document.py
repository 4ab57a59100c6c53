"""The report as an A4 PDF, laid out here on matplotlib figures (``PdfPages``).

Vector text and plots, no extra dependency: every block is placed by hand on a
page-sized ``Figure`` (inches measured down from the top of the page), a
paragraph wrapped by its DejaVu Sans text width, a table split across pages
with its header repeated (never a one- or two-row tail, a short table never
split), a heading kept with the start of what follows it, and each
:class:`~robotol.app.report.blocks.Plot` drawn into a subfigure of its page.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.backend_bases import RendererBase
    from matplotlib.figure import Figure, SubFigure
    from matplotlib.text import Text
    from matplotlib.textpath import TextToPath
    from matplotlib.transforms import Bbox

from robotol.app.report.blocks import Block, Heading, PageBreak, Paragraph, Plot, Report, Table
from robotol.core.io import atomic_file

__all__ = ["layout_problems", "render_pdf"]


def render_pdf(report: Report, path: str | os.PathLike[str]) -> int:
    """Write the report as an A4 PDF to ``path`` (atomically); return the page count."""
    from matplotlib.backends.backend_pdf import PdfPages

    pages = _paginate(report)
    target = Path(path)

    author = str(report.summary.get("author") or "") or "RoboTol"
    metadata = {"Title": f"{report.title} — RoboTol design report", "Author": author,
                "Subject": report.subtitle, "Creator": "RoboTol", "Keywords": "RoboTol design report"}
    with atomic_file.replacing(target) as tmp, PdfPages(tmp, metadata=metadata) as pdf:
        for number, page in enumerate(pages, start=1):
            pdf.savefig(_draw_page(report, page, number, len(pages)))
    return len(pages)


# ---- PDF layout (A4, inches; y measured down from the top of the page)


PAGE_W, PAGE_H = 8.27, 11.69
MARGIN_X, MARGIN_TOP, MARGIN_BOTTOM = 0.7, 0.75, 0.8
TEXT_W = PAGE_W - 2 * MARGIN_X
BODY_PT, NOTE_PT, TABLE_PT, CAPTION_PT = 9.5, 8.5, 7.6, 7.8
LINE = 1.38  # line height / font size
HEADING_PT = {1: 15.0, 2: 11.5}
#: Height of the strip below a plot that holds its figure legend, in.
LEGEND_STRIP = 0.3
COLOURS = {"text": "#1b1b1b", "note": "#555555", "head": "#08306b", "pass": "#e5f5e0",
           "fail": "#fde0dd", "pass_bar": "#31a354", "fail_bar": "#d62728", "th": "#08519c",
           "stripe": "#f3f6fb", "rule": "#ccccd6"}


@dataclass(frozen=True)
class _Placed:
    """One piece of a block placed on a page: ``top`` (in from the page top) and its height."""

    block: Block
    top: float
    height: float
    lines: tuple[str, ...] = ()       # wrapped paragraph lines
    rows: tuple[int, int] = (0, 0)    # table row range
    font: float = 0.0                 # table font size
    widths: tuple[float, ...] = ()    # table column widths, in


@functools.lru_cache(maxsize=4096)
def _text_width_in(text: str, size: float, bold: bool = False, italic: bool = False) -> float:
    """Width of ``text`` in DejaVu Sans (matplotlib's default font) at ``size`` pt, inches."""
    from matplotlib.font_manager import FontProperties

    prop = FontProperties(size=size, weight="bold" if bold else "normal",
                          style="italic" if italic else "normal")
    width, _, _ = _text_to_path().get_text_width_height_descent(text, prop, ismath=False)
    return float(width) / 72.0


@functools.lru_cache(maxsize=1)
def _text_to_path() -> TextToPath:
    from matplotlib.textpath import TextToPath

    return TextToPath()


def _wrap(text: str, size: float, width: float, bold: bool = False, italic: bool = False) -> list[str]:
    """``text`` in lines no wider than ``width`` (in) at ``size`` pt, measured in the weight drawn.

    A trial line is first estimated from its words' cached widths; only a line within a few per
    cent of ``width`` is measured whole (kerning across words is all that differs).
    """
    space = _text_width_in("a a", size, bold, italic) - 2 * _text_width_in("a", size, bold, italic)
    lines: list[str] = []
    for paragraph in text.split("\n"):
        words = paragraph.split(" ")
        line, estimate = "", 0.0
        for word in words:
            trial = f"{line} {word}" if line else word
            guess = estimate + (space if line else 0.0) + _text_width_in(word, size, bold, italic)
            too_wide = guess > width * 1.03 or (guess > width * 0.97
                                                and _text_width_in(trial, size, bold, italic) > width)
            if line and too_wide:
                lines.append(line)
                line, estimate = word, _text_width_in(word, size, bold, italic)
            else:
                line, estimate = trial, guess
        lines.append(line)
    return lines


def _table_layout(table: Table) -> tuple[float, tuple[float, ...]]:
    """Font size and column widths (in) that fit the table in the text width."""
    pad = 0.12
    for size in (TABLE_PT, 7.0, 6.4, 5.8, 5.2):
        widths = []
        for c, header in enumerate(table.columns):
            body = max((_text_width_in(row[c], size) for row in table.rows), default=0.0)
            widths.append(max(body, _text_width_in(header, size, bold=True)) + pad)
        if sum(widths) <= TEXT_W:
            break
    total = sum(widths)
    if total > TEXT_W:  # still too wide: squeeze proportionally (text may touch)
        widths = [w * TEXT_W / total for w in widths]
    return size, tuple(widths)


def _block_pieces(block: Block, space: float) -> list[_Placed]:
    """Split ``block`` into pieces: the first fits ``space`` (in) if it can, the rest a full page."""
    full = PAGE_H - MARGIN_TOP - MARGIN_BOTTOM
    if isinstance(block, Heading):
        size = HEADING_PT[block.level]
        return [_Placed(block, 0.0, size * 2.2 / 72.0)]
    if isinstance(block, Paragraph):
        size = BODY_PT if block.kind in ("body", "pass", "fail") else NOTE_PT
        verdict = block.kind in ("pass", "fail")
        inset = 0.18 if verdict else 0.0
        lines = _wrap(block.text, size, TEXT_W - 2 * inset, bold=verdict)  # drawn bold: measured bold
        line_h = size * LINE / 72.0
        pad = 0.14 if inset else 0.06
        per_page = max(1, int((full - pad) / line_h))
        fits = int((space - pad) / line_h)
        if fits >= len(lines):
            return [_Placed(block, 0.0, len(lines) * line_h + pad, lines=tuple(lines))]
        if verdict and len(lines) <= per_page:  # a verdict box is never split across pages
            return [_Placed(block, -1.0, 0.0),
                    _Placed(block, 0.0, len(lines) * line_h + pad, lines=tuple(lines))]
        pieces: list[_Placed] = []
        start = fits if fits >= 2 else 0  # no lone first line at a page foot
        if start:
            pieces.append(_Placed(block, 0.0, start * line_h + pad, lines=tuple(lines[:start])))
        while start < len(lines):
            chunk = tuple(lines[start:start + per_page])
            pieces += [_Placed(block, -1.0, 0.0),
                       _Placed(block, 0.0, len(chunk) * line_h + pad, lines=chunk)]
            start += per_page
        return pieces
    if isinstance(block, Table):
        size, widths = _table_layout(block)
        row_h = size * 1.9 / 72.0
        caption_h = (len(_caption_lines(block.caption)) * CAPTION_PT * LINE / 72.0 + 0.04) \
            if block.caption else 0.0
        head_h = row_h
        n = len(block.rows)
        pieces = []
        avail = space
        start = 0
        while True:
            fit = int((avail - head_h - caption_h - 0.1) / row_h)
            if fit < min(3, n - start) and avail < full:
                pieces.append(_Placed(block, -1.0, 0.0))  # page break marker
                avail = full
                continue
            if start == 0 and fit < n <= 12 and avail < full:  # a short table is never split
                pieces.append(_Placed(block, -1.0, 0.0))
                avail = full
                continue
            fit = max(1, fit)
            left = n - start - fit
            if 0 < left < 3:  # no one- or two-row tail on the next page
                if fit - (3 - left) >= 3:
                    fit -= 3 - left
                elif avail < full:
                    pieces.append(_Placed(block, -1.0, 0.0))
                    avail = full
                    continue
            stop = min(n, start + fit)
            pieces.append(_Placed(block, 0.0, head_h + (stop - start) * row_h + caption_h + 0.1,
                                  rows=(start, stop), font=size, widths=widths))
            start = stop
            if start >= n:
                return pieces
            pieces.append(_Placed(block, -1.0, 0.0))
            avail = full
    if isinstance(block, Plot):
        caption_lines = _wrap(block.caption, CAPTION_PT, TEXT_W, italic=True) if block.caption else []
        height = block.height + len(caption_lines) * CAPTION_PT * LINE / 72.0 + 0.15
        if height > space and space < full:
            return [_Placed(block, -1.0, 0.0), _Placed(block, 0.0, height, lines=tuple(caption_lines))]
        return [_Placed(block, 0.0, height, lines=tuple(caption_lines))]
    raise TypeError(f"unknown report block {block!r}")  # pragma: no cover


def _caption_lines(caption: str) -> list[str]:
    """A table caption wrapped to the text width, sized for its "(continued overleaf)" form."""
    return _wrap(f"{caption} (continued overleaf)", CAPTION_PT, TEXT_W - 0.05, italic=True)


def _paginate(report: Report) -> list[list[_Placed]]:
    """Place every block on A4 pages; a piece with ``top == -1`` asks for a new page."""
    full = PAGE_H - MARGIN_TOP - MARGIN_BOTTOM
    title_h = 0.75
    pages: list[list[_Placed]] = [[]]
    y = title_h  # the first page starts below the title
    blocks = list(report.blocks)
    for n, block in enumerate(blocks):
        if isinstance(block, PageBreak):
            if pages[-1]:
                pages.append([])
                y = 0.0
            continue
        if isinstance(block, Heading):
            # keep a heading with the start of what follows it
            follower = blocks[n + 1] if n + 1 < len(blocks) else None
            need = HEADING_PT[block.level] * 2.2 / 72.0 + _min_height(follower)
            if block.level == 2:  # keep a subsection's text with its first short table
                need = max(need, min(full, _run_height(blocks[n:])))
            if y + need > full and pages[-1]:
                pages.append([])
                y = 0.0
        for piece in _block_pieces(block, full - y):
            if piece.top < 0:
                if pages[-1]:
                    pages.append([])
                    y = 0.0
                continue
            if y + piece.height > full + 1e-9 and pages[-1]:
                pages.append([])
                y = 0.0
            pages[-1].append(_Placed(piece.block, y, piece.height, piece.lines, piece.rows,
                                     piece.font, piece.widths))
            y += piece.height + 0.08
    return [p for p in pages if p] or [[]]


def _run_height(blocks: Sequence[Block]) -> float:
    """Height of a heading, its paragraphs and its first table if that table is short (else 0)."""
    full = PAGE_H - MARGIN_TOP - MARGIN_BOTTOM
    total = 0.0
    for k, block in enumerate(blocks):
        if k and isinstance(block, Heading | PageBreak | Plot):
            return 0.0
        if isinstance(block, Table) and len(block.rows) > 12:
            return 0.0
        total += sum(piece.height + 0.08 for piece in _block_pieces(block, full) if piece.top >= 0)
        if isinstance(block, Table):
            return total
    return 0.0


def _min_height(block: Block | None) -> float:
    if isinstance(block, Paragraph):
        return 2 * BODY_PT * LINE / 72.0 + 0.1
    if isinstance(block, Table):
        size, _ = _table_layout(block)
        return 4 * size * 1.9 / 72.0
    if isinstance(block, Plot):
        return block.height + 0.3
    if isinstance(block, Heading):
        return HEADING_PT[block.level] * 2.2 / 72.0 + 2 * BODY_PT * LINE / 72.0
    return 0.0


#: A text drawn on a page and the frame it must stay inside: (artist, (x0, x1, top, bottom) in
#: inches from the page's left and top edges, what the frame is).
Frame = tuple["Text | SubFigure", tuple[float, float, float, float], str]


def _draw_page(report: Report, page: list[_Placed], number: int, total: int,
               frames: list[Frame] | None = None) -> Figure:
    from matplotlib.figure import Figure
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    has_plot = any(isinstance(piece.block, Plot) for piece in page)
    fig = Figure(figsize=(PAGE_W, PAGE_H), layout="constrained" if has_plot else None)
    if has_plot:  # lays out the axes inside each plot's subfigure; text is placed by hand
        engine = fig.get_layout_engine()
        assert isinstance(engine, ConstrainedLayoutEngine)
        engine.set(w_pad=0.0, h_pad=0.0, wspace=0.04, hspace=0.0)
    top0 = MARGIN_TOP
    sheet = (0.0, PAGE_W, 0.0, PAGE_H)

    def framed(artist: Text, frame: tuple[float, float, float, float], what: str) -> Text:
        if frames is not None:
            frames.append((artist, frame, what))
        return artist

    def fy(y_in: float) -> float:  # inches down from the page top -> figure fraction
        return 1.0 - y_in / PAGE_H

    def fx(x_in: float) -> float:
        return x_in / PAGE_W

    def rule(y_in: float, colour: str = COLOURS["rule"], width: float = 0.6,
             x0: float = MARGIN_X, x1: float = PAGE_W - MARGIN_X) -> None:
        fig.add_artist(Line2D([fx(x0), fx(x1)], [fy(y_in), fy(y_in)], color=colour,
                              linewidth=width, transform=fig.transFigure))

    if number == 1:
        framed(fig.text(fx(MARGIN_X), fy(top0 + 0.05), report.title, fontsize=19, weight="bold",
                        va="top", color=COLOURS["text"]), sheet, "title")
        framed(fig.text(fx(MARGIN_X), fy(top0 + 0.43), report.subtitle, fontsize=8.5, va="top",
                        color=COLOURS["note"]), sheet, "subtitle")
        rule(top0 + 0.66, COLOURS["th"], 2.0)
    # footer
    rule(PAGE_H - MARGIN_BOTTOM + 0.25)
    fig.text(fx(MARGIN_X), fy(PAGE_H - MARGIN_BOTTOM + 0.32), f"{report.title} — RoboTol design report",
             fontsize=7, va="top", color=COLOURS["note"])
    fig.text(fx(PAGE_W - MARGIN_X), fy(PAGE_H - MARGIN_BOTTOM + 0.32), f"page {number} of {total}",
             fontsize=7, va="top", ha="right", color=COLOURS["note"])

    for piece in page:
        y = top0 + piece.top
        block = piece.block
        if isinstance(block, Heading):
            size = HEADING_PT[block.level]
            framed(fig.text(fx(MARGIN_X), fy(y + size * 0.7 / 72.0), block.text, fontsize=size,
                            weight="bold", va="top", color=COLOURS["head"]),
                   (MARGIN_X, PAGE_W - MARGIN_X, y, y + piece.height + 0.02), "heading")
            if block.level == 1:
                rule(y + size * 2.0 / 72.0, COLOURS["rule"], 0.8)
        elif isinstance(block, Paragraph):
            verdict = block.kind in ("pass", "fail")
            size = BODY_PT if block.kind in ("body", "pass", "fail") else NOTE_PT
            inset = 0.18 if verdict else 0.0
            if verdict:
                fig.add_artist(Rectangle((fx(MARGIN_X), fy(y + piece.height - 0.02)),
                                         TEXT_W / PAGE_W, (piece.height - 0.04) / PAGE_H,
                                         facecolor=COLOURS[block.kind], edgecolor="none",
                                         transform=fig.transFigure))
                fig.add_artist(Rectangle((fx(MARGIN_X), fy(y + piece.height - 0.02)),
                                         0.05 / PAGE_W, (piece.height - 0.04) / PAGE_H,
                                         facecolor=COLOURS[block.kind + "_bar"], edgecolor="none",
                                         transform=fig.transFigure))
            line_h = size * LINE / 72.0
            y_text = y + (0.08 if verdict else 0.02)
            box = (MARGIN_X + (0.05 if verdict else 0.0), PAGE_W - MARGIN_X, y,
                   y + piece.height + (0.0 if verdict else 0.05))
            for k, line in enumerate(piece.lines):
                framed(fig.text(fx(MARGIN_X + inset), fy(y_text + k * line_h), line, fontsize=size,
                                va="top", weight="bold" if verdict else "normal",
                                color=COLOURS["note"] if block.kind == "note" else COLOURS["text"]),
                       box, "verdict box" if verdict else "paragraph")
        elif isinstance(block, Table):
            _draw_table(fig, block, piece, y, fx, fy, framed)
        elif isinstance(block, Plot):
            bottom = y + block.height
            # a subfigure fills its grid cell, ignoring a grid's margins: frame it with ratios
            # A figure legend gets a strip of its own below the plot: constrained layout does not
            # make room for a subfigure's "outside" legend, so it would cover the x labels.
            strip = LEGEND_STRIP
            grid = fig.add_gridspec(4, 3, width_ratios=(MARGIN_X, TEXT_W, MARGIN_X),
                                    height_ratios=(max(y, 1e-6), block.height - strip, strip,
                                                   max(PAGE_H - bottom, 1e-6)),
                                    wspace=0.0, hspace=0.0)
            sub = fig.add_subfigure(grid[1, 1])
            block.draw(sub)
            legends = list(getattr(sub, "legends", []))
            if legends:
                band = fig.add_subfigure(grid[2, 1])
                for legend in legends:
                    handles, labels = legend.legend_handles, [t.get_text() for t in legend.get_texts()]
                    columns = getattr(legend, "_ncols", len(labels))
                    legend.remove()
                    band.legend(handles, labels, loc="center", ncols=columns, fontsize="small",
                                frameon=False, columnspacing=1.0, handlelength=1.5, handletextpad=0.5)
                if frames is not None:
                    frames.append((band, (MARGIN_X, PAGE_W - MARGIN_X, bottom - strip, bottom), "plot"))
            else:
                grid.set_height_ratios((max(y, 1e-6), block.height, 1e-6, max(PAGE_H - bottom, 1e-6)))
            for k, line in enumerate(piece.lines):
                framed(fig.text(fx(MARGIN_X), fy(bottom + 0.06 + k * CAPTION_PT * LINE / 72.0), line,
                                fontsize=CAPTION_PT, va="top", color=COLOURS["note"], style="italic"),
                       (MARGIN_X, PAGE_W - MARGIN_X, bottom, y + piece.height + 0.05), "plot caption")
            if frames is not None:
                frames.append((sub, (MARGIN_X, PAGE_W - MARGIN_X, y, bottom), "plot"))
    return fig


def _draw_table(fig: Figure, table: Table, piece: _Placed, y: float,
                fx: Callable[[float], float], fy: Callable[[float], float],
                framed: Callable[[Text, tuple[float, float, float, float], str], Text]) -> None:
    from matplotlib.patches import Rectangle

    size, widths = piece.font, piece.widths
    row_h = size * 1.9 / 72.0
    width = sum(widths)
    x0 = MARGIN_X

    def band(top: float, colour: str) -> None:
        fig.add_artist(Rectangle((fx(x0), fy(top + row_h)), width / PAGE_W, row_h / PAGE_H,
                                 facecolor=colour, edgecolor="none", transform=fig.transFigure))

    def cells(top: float, values: Sequence[str], header: bool) -> None:
        x = x0
        for value, w, align in zip(values, widths, table.align, strict=True):
            cell = (x, x + w, top, top + row_h)
            if header:
                framed(fig.text(fx(x + w / 2), fy(top + row_h / 2), value, fontsize=size, va="center",
                                ha="center", weight="bold", color="white"), cell, "table header cell")
            else:
                tx = x + 0.06 if align == "l" else x + w - 0.06
                framed(fig.text(fx(tx), fy(top + row_h / 2), value, fontsize=size, va="center",
                                ha="left" if align == "l" else "right",
                                color=COLOURS["fail_bar"] if value == "FAIL" else COLOURS["text"],
                                weight="bold" if value == "FAIL" else "normal"), cell, "table cell")
            x += w

    band(y, COLOURS["th"])
    cells(y, table.columns, True)
    start, stop = piece.rows
    for k, r in enumerate(range(start, stop)):
        top = y + row_h * (k + 1)
        if k % 2 == 1:
            band(top, COLOURS["stripe"])
        cells(top, table.rows[r], False)
    end = y + row_h * (stop - start + 1)
    from matplotlib.lines import Line2D

    fig.add_artist(Line2D([fx(x0), fx(x0 + width)], [fy(end), fy(end)], color=COLOURS["rule"],
                          linewidth=0.6, transform=fig.transFigure))
    if table.caption:
        text = table.caption if stop >= len(table.rows) else f"{table.caption} (continued overleaf)"
        lines = _wrap(text, CAPTION_PT, TEXT_W - 0.05, italic=True)
        bottom = y + piece.height + 0.05
        for k, line in enumerate(lines):
            framed(fig.text(fx(x0), fy(end + 0.05 + k * CAPTION_PT * LINE / 72.0), line, fontsize=CAPTION_PT,
                            va="top", color=COLOURS["note"], style="italic"),
                   (MARGIN_X, PAGE_W - MARGIN_X, end, bottom), "table caption")


# ---- layout check: every text inside its frame and the page, no legend on the data


#: Resolution the layout check draws at (the PDF itself is vector: its text has no hinting).
CHECK_DPI = 288


def layout_problems(report: Report) -> list[str]:
    """Every text of the laid-out PDF that leaves its frame or the page, and every plot whose
    legend covers data, labels or ticks or whose tick labels run together (empty: none).

    The pages are drawn as :func:`render_pdf` draws them and each text is measured by the
    renderer (its ink extent), so what is checked is what is printed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    problems: list[str] = []
    pages = _paginate(report)
    for number, page in enumerate(pages, start=1):
        frames: list[Frame] = []
        fig = _draw_page(report, page, number, len(pages), frames)
        fig.set_dpi(CHECK_DPI)  # hinting at screen resolution widens small text by whole pixels
        canvas = FigureCanvasAgg(fig)
        renderer = canvas.get_renderer()
        if any(what == "plot" for _, _, what in frames):
            fig.draw_without_rendering()  # lays out the plots' axes; nothing is rasterised
        dpi = fig.dpi
        for artist, (x0, x1, top, bottom), what in frames:
            if what == "plot" or not isinstance(artist, Text):  # a plot's subfigure; else a text
                problems += [f"page {number}: {p}" for p in _plot_problems(artist, renderer)]
                continue
            box = artist.get_window_extent(renderer)
            left, right = box.x0 / dpi, box.x1 / dpi
            upper, lower = PAGE_H - box.y1 / dpi, PAGE_H - box.y0 / dpi
            slack = 0.01
            if left < x0 - slack or right > x1 + slack or upper < top - slack or lower > bottom + slack:
                problems.append(f"page {number}: {what} text {artist.get_text()[:60]!r} spans "
                                f"x {left:.2f}-{right:.2f} in, y {upper:.2f}-{lower:.2f} in, outside its "
                                f"frame x {x0:.2f}-{x1:.2f}, y {top:.2f}-{bottom:.2f}")
            if left < 0 or right > PAGE_W or upper < 0 or lower > PAGE_H:
                problems.append(f"page {number}: {what} text {artist.get_text()[:60]!r} leaves the page")
    return problems


def _overlap(a: Bbox, b: Bbox, pad: float = 0.0) -> bool:
    return a.x0 < b.x1 - pad and b.x0 < a.x1 - pad and a.y0 < b.y1 - pad and b.y0 < a.y1 - pad


def _plot_problems(sub: Artist, renderer: RendererBase) -> list[str]:
    from matplotlib.axes import Axes
    from matplotlib.patches import Rectangle

    out = []
    axes = [ax for ax in sub.get_children() if isinstance(ax, Axes)]  # what has x tick labels
    for legend in getattr(sub, "legends", []):   # a figure legend (rows below the plots)
        frame = legend.get_window_extent(renderer)
        for ax in axes:
            for label in (ax.xaxis.label, ax.yaxis.label, ax.title, *ax.get_xticklabels()):
                shown = label.get_visible() and label.get_text()
                if shown and _overlap(frame, label.get_window_extent(renderer), pad=0.5):
                    out.append(f"the plot legend covers {label.get_text()!r}")
    for ax in axes:
        title = ax.get_title() or ax.get_xlabel() or "a plot"
        ticks = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        extents = [t.get_window_extent(renderer) for t in ticks]
        for k in range(1, len(extents)):
            if _overlap(extents[k - 1], extents[k], pad=0.5):
                out.append(f"{title!r}: x tick labels {ticks[k - 1].get_text()!r} and "
                           f"{ticks[k].get_text()!r} run together")
        legend = ax.get_legend()
        if legend is None:
            continue
        frame = legend.get_window_extent(renderer)
        labels = [ax.xaxis.label, ax.yaxis.label, ax.title, *ticks]
        for label in labels:
            shown = label.get_visible() and label.get_text()
            if shown and _overlap(frame, label.get_window_extent(renderer)):
                out.append(f"{title!r}: the legend covers {label.get_text()!r}")
        for patch in ax.patches:
            if isinstance(patch, Rectangle) and patch.get_visible() and patch.get_height() != 0 \
                    and _overlap(frame, patch.get_window_extent(renderer), pad=0.5):
                out.append(f"{title!r}: the legend covers a bar or histogram column")
                break
    return out
