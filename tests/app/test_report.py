"""The design report: content against independent numbers, PDF validity and page count, atomic writes."""

from __future__ import annotations

import base64
import html
import json
import math
import re
from dataclasses import replace

import pytest

from robotol.app.cli import main
from robotol.app.report import (
    PageBreak,
    Paragraph,
    Plot,
    Report,
    ReportError,
    ReportOptions,
    Table,
    build_report,
    render_html,
    render_pdf,
    write_report,
)
from robotol.core.io.project import SAMPLES_DIR, load_sample
from robotol.core.model import Tolerance
from robotol.core.serial.check import check_study

LEVELS = 2  # corners: 4,096 combinations per pose keep the tests fast
SMALL = ReportOptions(levels=LEVELS, scatter_points=300, source="sample:robot-a", scope="survey")
TABLES = replace(SMALL, plots=False)  # for tests of the numbers only: no figures to render


def pdf_page_count(data: bytes) -> int:
    """Pages of a PDF by its page objects (``/Type /Page``, not ``/Pages``)."""
    return len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", data))


@pytest.fixture(scope="module")
def robot_a_report() -> Report:
    return build_report(load_sample("robot-a"), SMALL)


@pytest.fixture(scope="module")
def robot_a_html(robot_a_report: Report) -> str:
    return render_html(robot_a_report)


def test_html_has_every_tolerance_of_the_sample_file(robot_a_html: str) -> None:
    # Oracle: the sample's JSON read directly, not through core's model.
    doc = json.loads((SAMPLES_DIR / "robot-a.robotol.json").read_text(encoding="utf-8"))
    found = 0
    for number, joint in enumerate(doc["robots"][0]["joints"], start=1):
        for name, (lower, upper) in joint.get("tolerances", {}).items():
            row = re.search(rf"<tr><td class=\"l\">{name}{number}</td>(.*?)</tr>", robot_a_html)
            assert row, f"no tolerance row for {name}{number}"
            cells = re.findall(r"<td[^>]*>(.*?)</td>", row.group(1))
            # Angles in the project's unit, degrees by default (robot A's joints are revolute).
            shown = math.degrees(1.0) if name in ("q", "theta", "alpha", "beta") else 1.0
            assert float(cells[1]) == pytest.approx(lower * shown, rel=1e-5)  # 6 significant digits
            assert float(cells[2]) == pytest.approx(upper * shown, rel=1e-5)
            assert float(cells[3]) == pytest.approx((upper - lower) * shown, rel=1e-3)
            assert cells[4] == ("°" if shown != 1.0 else "mm")
            found += 1
    assert found == 12


def test_the_project_angle_unit_reaches_the_report() -> None:
    from dataclasses import replace

    from robotol.core.model import DisplaySettings

    project = load_sample("robot-a")
    html = render_html(build_report(replace(project, display=DisplaySettings("rad")), SMALL))
    lower = project.main.robot.tolerance("q1").lower
    cells = re.findall(r"<td[^>]*>(.*?)</td>",
                       re.search(r"<tr><td class=\"l\">q1</td>(.*?)</tr>", html).group(1))
    assert float(cells[1]) == pytest.approx(lower, rel=1e-6)
    assert cells[4] == "rad"
    # The survey poses too: headers in rad, values the poses' own (4 decimals).
    assert "q1 [rad]" in html
    assert "q1 [°]" not in html
    assert "[deg]" not in html
    first = project.main.poses[0]
    after = html[html.index("q1 [rad]"):]  # the survey-pose table
    row = re.search(r"<tr><td class=\"l\">1</td>((?:<td class=\"r\">[^<]*</td>){6})</tr>", after)
    shown = [float(v) for v in re.findall(r">([^<]*)</td>", row.group(1))]
    assert shown == pytest.approx(list(first), abs=5e-5)


def test_html_states_the_verdict_and_the_exact_check(robot_a_html: str) -> None:
    check = check_study(load_sample("robot-a").main, levels=LEVELS)
    assert check.passed
    assert "PASS" in robot_a_html
    assert "FAIL" not in robot_a_html
    for k, pose in enumerate(check.poses, start=1):
        assert f"<td class=\"l\">{k}</td><td class=\"r\">{pose.combinations:,}</td>" \
               f"<td class=\"r\">{pose.max_distance:.6f}</td>" in robot_a_html


def test_html_is_self_contained(robot_a_html: str) -> None:
    assert not re.search(r"<(script|link|iframe)\b", robot_a_html)
    assert not re.search(r"(src|href)=\"(?!data:)", robot_a_html)
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', robot_a_html)
    assert len(images) == 3
    for data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"


def test_iso_grade_column_matches_the_computed_table(robot_a_html: str) -> None:
    # d1 = 335 mm ±0.15: IT10 for 315–400 mm is 230 µm (±0.115) <= ±0.15 < IT11's ±0.18.
    from robotol.core.allocation.iso286 import it_value_um

    assert it_value_um(10, 335) / 2e3 <= 0.15 < it_value_um(11, 335) / 2e3
    row = re.search(r"<tr><td class=\"l\">d1</td>(.*?)</tr>", robot_a_html).group(1)
    assert "IT10" in row
    # q1 ±h rad read as an encoder of N = 2π/h counts per revolution (h from the sample file).
    doc = json.loads((SAMPLES_DIR / "robot-a.robotol.json").read_text(encoding="utf-8"))
    lower, upper = doc["robots"][0]["joints"][0]["tolerances"]["q"]
    row = re.search(r"<tr><td class=\"l\">q1</td>(.*?)</tr>", robot_a_html).group(1)
    assert f"{2 * math.pi / max(-lower, upper):,.0f} counts/rev" in row


def test_failing_robot_is_reported_as_fail() -> None:
    project = load_sample("robot-a")
    loose = project.main.robot.with_tolerances(
        {pid: tol.scaled(3.0) for pid, tol in project.main.robot.tolerances().items()})
    project = project.replace_study(0, project.main.with_robot(loose))
    expected = check_study(project.main, levels=LEVELS)
    assert not expected.passed  # the oracle: tolerances three times as wide break r
    report = build_report(project, TABLES)
    assert report.passed is False
    text = render_html(report)
    assert "FAIL" in text
    assert f"{sum(p.outside for p in expected.poses):,} of" in text


def test_pdf_is_valid_with_one_page_per_planned_page(robot_a_report: Report, tmp_path) -> None:
    out = tmp_path / "robot-a.pdf"
    pages = write_report(robot_a_report, out)
    data = out.read_bytes()
    assert data.startswith(b"%PDF-")
    assert data.rstrip().endswith(b"%%EOF")
    assert pdf_page_count(data) == pages
    assert 3 <= pages <= 6
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left


def test_pdf_page_count_follows_page_breaks_and_long_tables(tmp_path) -> None:
    blocks = (Paragraph("one"), PageBreak(), Paragraph("two"), PageBreak(), Paragraph("three"))
    report = Report("breaks", "test", blocks)
    assert render_pdf(report, tmp_path / "b.pdf") == 3
    assert pdf_page_count((tmp_path / "b.pdf").read_bytes()) == 3
    # 300 rows of a table cannot fit one A4 page (a row is at least 7 pt high) but do fit ten.
    rows = tuple((str(k), f"{k * 0.5:.1f}") for k in range(300))
    long = Report("long", "test", (Table(("k", "value"), rows, caption="long"),))
    pages = render_pdf(long, tmp_path / "t.pdf")
    assert pdf_page_count((tmp_path / "t.pdf").read_bytes()) == pages
    assert 300 * 7 / 72 / 11.69 < pages <= 10


def test_error_leaves_no_half_written_report(tmp_path) -> None:
    def broken(fig):
        fig.add_subplot(1, 1, 1).plot([0, 1])
        raise RuntimeError("plot failed")

    report = Report("broken", "test", (Paragraph("before the plot"), Plot(broken, "bad")))
    for name in ("old.pdf", "old.html"):
        target = tmp_path / name
        target.write_bytes(b"the earlier report")
        with pytest.raises(RuntimeError, match="plot failed"):
            write_report(report, target)
        assert target.read_bytes() == b"the earlier report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.html", "old.pdf"]


def test_bad_output_names_are_refused(robot_a_report: Report, tmp_path) -> None:
    with pytest.raises(ReportError, match=r"\.docx"):
        write_report(robot_a_report, tmp_path / "r.docx")
    with pytest.raises(ReportError, match="does not exist"):
        write_report(robot_a_report, tmp_path / "missing" / "r.html")


def test_unknown_robot_and_bad_levels_are_refused() -> None:
    project = load_sample("robot-a")
    with pytest.raises(ReportError, match="no robot named nope"):
        build_report(project, ReportOptions(robots=("nope",)))
    with pytest.raises(ReportError, match="levels must be >= 2"):
        build_report(project, ReportOptions(levels=1))


def test_delta_design_report_shows_the_designed_tolerances() -> None:
    from robotol.core.delta import ITEMS, check_design, design_tolerances

    project = load_sample("delta")
    before = check_design(project.delta)
    assert not before.passed  # the sample's first guess breaks f_max at one pose
    plain = build_report(project, ReportOptions(plots=False, scope="survey"))
    assert plain.passed is False
    assert "FAIL" in render_html(plain)
    report = build_report(project, ReportOptions(allocate=True, plots=False, scope="survey"))
    design = design_tolerances(project.delta)
    assert report.passed is True
    text = render_html(report)
    for item, width in zip(ITEMS, design.widths, strict=True):
        row = re.search(rf"<tr><td class=\"l\">{item}</td>(.*?)</tr>", text.split("Final tolerances")[1])
        cells = re.findall(r"<td[^>]*>(.*?)</td>", row.group(1))
        assert float(cells[5]) == pytest.approx(width * 1e3, abs=0.006)  # t [µm], 2 decimals
    assert f"{design.cost:.5g}" in text


def test_transfer_report_shows_the_working() -> None:
    sample = load_sample("robot-a")
    target = load_sample("robot-family").study("robot-b")
    report = build_report(sample, replace(TABLES, targets=(target,)))
    names = [r["name"] for r in report.summary["robots"]]
    assert names == ["robot-a", "robot-b"]
    text = render_html(report)
    assert "Problem 1" in text
    assert "Transfer to robot-b" in text
    # robot B is robot A at half size (Table 3): Problem 1 halves every link tolerance.
    a_tol = sample.main.robot.tolerances()
    b_tol = report.summary["robots"][1]["tolerances"]
    assert Tolerance(*b_tol["d1"]).width == pytest.approx(a_tol["d1"].width / 2, rel=1e-9)


def test_autofix_option_reports_the_steps() -> None:
    report = build_report(load_sample("robot-a"), replace(TABLES, autofix=True))
    text = render_html(report)
    assert "Design working: auto-fix" in text
    assert re.search(r"<td class=\"r\">0</td><td class=\"l\">start</td>", text)


def test_cli_report_writes_html_and_pdf(tmp_path, capsys) -> None:
    html_out = tmp_path / "a.html"
    assert main(["report", "--scope", "survey",
                 "sample:robot-a", "-o", str(html_out), "--levels", "2", "--no-plots",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == {"output": str(html_out), "format": "html", "pages": 1, "passed": True,
                   "scope": "survey",
                   "robots": [{"name": "robot-a", "kind": "serial", "passed": True,
                               "verdict": "pass", "scope": "survey"}]}
    assert "<!DOCTYPE html>" in html_out.read_text(encoding="utf-8")
    pdf_out = tmp_path / "d.pdf"
    assert main(["report", "--scope", "survey",
                 "sample:delta", "-o", str(pdf_out), "--allocate", "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert f"wrote {pdf_out} (PDF," in err
    assert "delta PASS" in err
    assert pdf_out.read_bytes().startswith(b"%PDF-")


def test_cli_report_errors_name_the_input(tmp_path, capsys) -> None:
    assert main(["report", "--scope", "survey", "sample:robot-a", "-o", str(tmp_path / "a.txt")]) == 2
    assert "a.txt: the report must end in .html or .pdf" in capsys.readouterr().err
    assert main(["report", "--scope", "survey", "sample:nope", "-o", str(tmp_path / "a.html")]) == 2
    assert "no bundled sample 'nope'" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


# ---- A report a reviewer signs (issue 16 items 5, 6)


def test_title_block_assumptions_and_no_cli_advice(tmp_path, capsys) -> None:
    out = tmp_path / "a.html"
    assert main(["report", "--scope", "survey",
                 "sample:robot-a", "-o", str(out), "--levels", "2", "--no-plots",
                 "--author", "J. Doe", "--revision", "B"]) == 0
    capsys.readouterr()
    text = out.read_text(encoding="utf-8")
    for field, entry in (("author", "J. Doe"), ("revision", "B"), ("project", "Robot A"),
                         ("RoboTol version", "")):
        assert re.search(rf"<td class=\"l\">{field}</td><td class=\"l\">{re.escape(entry)}", text)
    assert "Assumptions and limits" in text
    for phrase in ("Rigid links", "exact at these grid points", "continuous tolerance box",
                   "at the 10 survey poses", "neither searched nor certified", "thermal drift",
                   "compliance", "repeatability"):
        assert phrase in text, phrase
    for spec in ("sample:robot-a", "sample:delta"):
        report = build_report(load_sample(spec.split(":")[1]), replace(TABLES, allocate=True))
        body = " ".join(b.text for b in report.blocks if isinstance(b, Paragraph))
        body += " ".join(" ".join(" ".join(r) for r in b.rows) + b.caption
                         for b in report.blocks if isinstance(b, Table))
        assert not re.search(r"(?<![\w-])--[a-z]", body), spec       # no command-line options
        assert not re.search(r"\brobotol [a-z]", body), spec       # no "robotol check ..."


def test_delta_verdict_names_its_governing_model() -> None:
    from robotol.core.delta import check_design, design_tolerances

    project = load_sample("delta")
    report = build_report(project, ReportOptions(allocate=True, plots=False, scope="survey"))
    text = html.unescape(render_html(report))
    check = check_design(design_tolerances(project.delta).robot)
    assert "PASS by the closed-loop σ model (governs)" in text
    eq19_max = max(p.f_eq19 for p in check.poses)
    assert eq19_max > check.f_max                    # the paper's estimate alone would fail ...
    ratio = eq19_max / check.max_f
    assert f"paper's Eq. 19 estimate — not used for the verdict, ratio {ratio:.2f}" in text
    record = report.summary["robots"][-1]
    assert record["governing_model"] == "closed_loop"
    assert record["passed"] is check.passed is True  # ... the verdict is the core check's
    assert record["f"] == pytest.approx(check.f)
    assert [p["passed"] for p in record["check"]["poses"]] == [p.passed for p in check.poses]


def test_drawing_values_follow_the_rounding_settings() -> None:
    from robotol.app.report.drawing import drawing_values
    from robotol.core.allocation.iso286 import GRADES, it_value_um, round_down_to_grade
    from robotol.core.model import AllocationSettings

    robot = load_sample("robot-a").main.robot
    odd = robot.with_tolerances({"d1": Tolerance(-0.1234, 0.1234), "a2": Tolerance(-0.0567, 0.0891),
                                 "q1": Tolerance(-0.000393, 0.000393)})
    # ISO grades: d1 335 mm ±0.1234 -> IT10 (230 µm, ±0.115), and the grade shown is that one
    iso = {v.parameter: v for v in drawing_values(odd, AllocationSettings(iso_grades=True))}
    assert iso["d1"].drawing == Tolerance(-0.115, 0.115)
    assert iso["d1"].rule == "ISO 286 IT10"
    assert iso["d1"].meaning.startswith("IT10 ")
    assert it_value_um(10, 335) == 230
    # a grid: each deviation rounded toward nominal, the grade of the rounded width
    grid = {v.parameter: v for v in drawing_values(odd, AllocationSettings(link_grid=0.01))}
    assert grid["a2"].drawing == Tolerance(-0.05, 0.08)
    assert grid["a2"].rule == "grid 0.01 mm"
    grade = round_down_to_grade(0.13 / 2, 270.0, GRADES)
    assert grid["a2"].meaning.startswith(f"IT{grade[0]} ")
    # encoders: the coarsest listed resolution inside the checked one (2π/16000 ≈ 0.0003927)
    enc = {v.parameter: v for v in drawing_values(odd, AllocationSettings(encoder_counts=(4096, 16000,
                                                                                          65536)))}
    assert enc["q1"].drawing.upper == pytest.approx(2 * math.pi / 16000)
    assert enc["q1"].rule == "encoder 2π/16000"
    # nothing set: lengths to 1 µm, joints to 1 µrad
    plain = {v.parameter: v for v in drawing_values(odd, AllocationSettings())}
    assert plain["d1"].drawing == Tolerance(-0.123, 0.123)
    assert plain["q1"].drawing == Tolerance(-0.000393, 0.000393)
    for values in (iso, grid, plain):
        for v in values.values():                     # the drawing interval lies inside the checked
            assert v.checked.lower - 1e-12 <= v.drawing.lower <= v.drawing.upper <= \
                v.checked.upper + 1e-12, v


def test_report_has_values_for_the_drawing() -> None:
    text = render_html(build_report(load_sample("robot-a"), TABLES))
    part = text.split("Values for the drawing")[1]
    assert "encoder 2π/16000" in part
    assert "encoder 2π/20000" not in part             # ±0.000314 < 2π/20000: never widened (issue 26)
    assert "The same verification of exactly these values: PASS at the 10 survey poses" in part
