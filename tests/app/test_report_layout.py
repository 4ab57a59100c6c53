"""The PDF layout never overflows (issue 26): every text inside its frame (verdict box, table cell,
caption, page), verdict boxes never split across pages, legends off the data and tick labels apart.

The oracle is the renderer: each page is drawn as ``render_pdf`` draws it and every text's ink
extent is measured by matplotlib's Agg renderer, independently of the layout's own width estimate.
"""

from __future__ import annotations

import pytest

from robotol.app.report import Paragraph, Report, ReportOptions, build_report
from robotol.app.report.pdf_document import _paginate, layout_problems
from robotol.core.io.project import load_sample
from robotol.core.io.urdf import import_urdf, urdf_project
from tests.core.test_urdf import robots_dir

OPTIONS = ReportOptions(levels=2, scatter_points=20, scope="survey")


def _project(name: str):
    if name == "ur5":
        imported = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", "world", "tool0")
        return urdf_project(imported, "ur5_robot.urdf", poses=3)
    return load_sample(name)


@pytest.mark.parametrize("name", ["robot-a", "delta", "ur5"])
def test_every_text_stays_inside_its_frame_and_the_page(name: str) -> None:
    report = build_report(_project(name), OPTIONS)
    assert layout_problems(report) == []


def test_a_long_bold_verdict_is_wrapped_as_it_is_drawn() -> None:
    verdict = Paragraph("PASS at the 10 survey poses and over the workspace (joint ranges) — "
                        + "every combination lies inside r = 1 mm with the tolerances listed; " * 6, "pass")
    report = Report(title="t", subtitle="s", blocks=(verdict,), summary={})
    assert layout_problems(report) == []


def test_a_verdict_box_is_never_split_across_pages() -> None:
    verdict = Paragraph("FAIL at the 10 survey poses — " + "the distance exceeds r at pose 3; " * 12, "fail")
    for n in range(10, 40):                                  # the box starts at every height of a page
        filler = tuple(Paragraph("A line of body text that fills the page. " * 3) for _ in range(n))
        report = Report(title="t", subtitle="s", blocks=(*filler, verdict), summary={})
        pages = [[piece.block for piece in page] for page in _paginate(report)]
        assert sum(verdict in page for page in pages) == 1, n  # the box sits on one page, whole
