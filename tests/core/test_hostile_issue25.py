"""The reproducers of issue 25, standing: each a one-line domain error (exit 2), never a
traceback or a hang, and the size bounds that keep memory and time in check.

Huge inputs are made sparse (``truncate``) or from repeated bytes, so every test is quick;
``benchmarks/bench_hostile_inputs.py`` measures the full-size cases.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from robotol.app.cli import main
from robotol.core import limits
from robotol.core.io import urdf
from robotol.core.io.bounded_json import BoundedJSONError, read_json
from robotol.core.io.excel import WorkbookError, export_workbook, importer, read_workbook
from robotol.core.io.project import (
    ProjectFileError,
    load_project,
    load_sample,
    project_from_dict,
    project_to_dict,
)
from robotol.core.io.stored_results import load_project_and_results

ROBOT_A = project_to_dict(load_sample("robot-a"))


def _cli(*args: str) -> tuple[int, str]:
    """Exit code and stderr of ``robotol ARGS`` run in this process."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(list(args))
    return code, err.getvalue()


def _one_line_refusal(code: int, err: str, *words: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, err
    for word in words:
        assert word in lines[0], (word, lines[0])


def _urdf_text(limit: str = "") -> str:
    return ('<robot name="r"><link name="a"/><link name="b"/>'
            '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>'
            f'<axis xyz="0 0 1"/>{limit}</joint></robot>')


# ---- 1, 2: ranges of ±1e308 (URDF and project), and the other meaningless values


def test_1_a_urdf_with_limits_of_1e308_is_refused_naming_the_joint(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(_urdf_text('<limit lower="-1e308" upper="1e308"/>'))
    code, err = _cli("import", str(path), "-o", str(tmp_path / "out.robotol.json"))
    _one_line_refusal(code, err, str(path), "'j1'", "joint range")
    assert not (tmp_path / "out.robotol.json").exists()


def test_2_a_project_with_ranges_of_1e308_is_refused_before_the_workspace_check(tmp_path):
    doc = json.loads(json.dumps(ROBOT_A))
    doc["robots"][0]["joints"][2]["qlim"] = [-1e308, 1e308]
    path = tmp_path / "p.robotol.json"
    path.write_text(json.dumps(doc))
    code, err = _cli("check", str(path), "--scope", "workspace")
    _one_line_refusal(code, err, str(path), "joint 3 joint range")


def _set(doc: dict, path: tuple, value: object) -> dict:
    doc = json.loads(json.dumps(doc))
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return doc


@pytest.mark.parametrize(("path", "value", "words"), [
    (("version",), True, '"version" must be an integer'),
    (("version",), -5, '"version" -5'),
    (("version",), 0, '"version" 0'),
    (("name",), "robot \ud800", "control character"),
    (("robots", 0, "name"), "a\udfffb", "control character"),
    (("robots", 0, "joints", 0, "d"), 1e308, "joint 1 d"),
    (("robots", 0, "joints", 1, "a"), -1e308, "joint 2 a"),
    (("robots", 0, "joints", 0, "alpha"), 1e308, "joint 1 alpha"),
    (("robots", 0, "tool"), [0.0, 0.0, 1e308], "tool z"),
    (("robots", 0, "poses", 0), [1e308, 0, 0, 0, 0, 0], "survey pose 1 q1"),
    (("robots", 0, "joints", 0, "qlim"), [-1e308, 1e308], "joint 1 joint range"),
    (("robots", 0, "radius"), 1e-320, "radius"),
    (("robots", 0, "radius"), 1e308, "radius"),
])
def test_meaningless_values_are_refused_naming_the_field(path, value, words):
    doc = _set(ROBOT_A, path, value)
    with pytest.raises(ProjectFileError) as refused:
        project_from_dict(doc, "p.robotol.json")
    assert str(refused.value).startswith("p.robotol.json: ")
    assert words in str(refused.value)


def test_the_bounds_leave_real_robots_alone():
    """Every bundled sample, and values at the bounds themselves, still load."""
    for name in ("robot-a", "robot-family", "puma560", "delta"):
        load_project(f"sample:{name}")
    doc = _set(ROBOT_A, ("robots", 0, "joints", 0, "d"), limits.MAX_LENGTH_MM)
    doc = _set(doc, ("robots", 0, "radius"), limits.MIN_RADIUS_MM)
    doc = _set(doc, ("robots", 0, "joints", 0, "qlim"), [-limits.MAX_JOINT_ANGLE_RAD, 0.0])
    project = project_from_dict(doc)
    assert project.main.robot.joints[0].d == limits.MAX_LENGTH_MM
    assert project.main.radius == limits.MIN_RADIUS_MM


# ---- 3: symlink loops as outputs


def test_3_export_to_a_symlink_loop_is_refused_before_any_check(tmp_path):
    loop = tmp_path / "a.xlsx"
    os.symlink(loop.name, loop)
    start = time.monotonic()
    code, err = _cli("export", "sample:robot-a", str(loop))
    _one_line_refusal(code, err, str(loop), "loops")
    assert time.monotonic() - start < 5.0  # refused before the exact check, not after it


def test_3_import_to_a_symlink_loop_is_refused(tmp_path):
    source = tmp_path / "r.urdf"
    source.write_text(_urdf_text())
    loop_a, loop_b = tmp_path / "a.robotol.json", tmp_path / "b.robotol.json"
    os.symlink(loop_b.name, loop_a)
    os.symlink(loop_a.name, loop_b)
    code, err = _cli("import", str(source), "-o", str(loop_a))
    _one_line_refusal(code, err, str(loop_a), "loops")


# ---- 5: stored allocations the loader used to accept


def _allocation_doc(tmp_path: Path, mutate) -> Path:
    """Robot A with a well-formed stored allocation (copied from a tiny real one), then mutated."""
    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.io.stored_results import StoredResult, inputs_hash, save_project_with_results
    from robotol.core.model import RobotStudy

    project = load_sample("robot-a")
    study = RobotStudy(project.main.robot, project.main.radius, project.main.poses[:1])
    result = allocate(study, levels=2).to_dict()
    path = tmp_path / "p.robotol.json"
    digest = inputs_hash("allocation", project, study.robot.name)
    plain = json.loads(json.dumps(result, default=float))
    stored = StoredResult("allocation", study.robot.name, digest, plain)
    save_project_with_results(project, [stored], path)
    doc = json.loads(path.read_text())
    mutate(doc["results"]["items"][0]["result"])
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(("mutation", "words"), [
    (lambda r: r.pop("check"), '"check" must be an object'),
    (lambda r: r.__setitem__("cost", "cheap"), '"allocation.cost" must be a finite number'),
    (lambda r: r["check"].__setitem__("radius", "1"), '"check.radius" must be a finite number'),
    (lambda r: r["check"].__setitem__("passed", "yes"), '"check.passed" must be true or false'),
    (lambda r: r["groups"]["link"]["solver"].pop("nit"), '"groups.link.solver.nit"'),
    (lambda r: r["check"]["poses"][0].__setitem__("outside", 1.5), '"check.poses[0].outside"'),
])
def test_5_a_malformed_stored_allocation_is_refused_by_the_loader(tmp_path, mutation, words):
    path = _allocation_doc(tmp_path, mutation)
    with pytest.raises(ProjectFileError) as refused:
        load_project_and_results(path)
    assert str(refused.value).startswith(f"{path}: \"results\"[0]")
    assert words in str(refused.value)


def test_5_a_well_formed_stored_allocation_still_loads(tmp_path):
    path = _allocation_doc(tmp_path, lambda r: None)
    _, results = load_project_and_results(path)
    assert [r.kind for r in results] == ["allocation"]


# ---- 6: a FIFO is not a URDF


def test_6_importing_a_fifo_urdf_ends_at_once(tmp_path):
    fifo = tmp_path / "x.urdf"
    os.mkfifo(fifo)
    done = subprocess.run([sys.executable, "-m", "robotol.app.cli", "import", str(fifo), "-o",
                           str(tmp_path / "out.robotol.json")], capture_output=True, text=True, timeout=60)
    _one_line_refusal(done.returncode, done.stderr, str(fifo), "not a regular file")


# ---- Memory and time: sizes checked before anything is parsed


def test_a_project_over_the_size_limit_is_refused_from_its_size(tmp_path):
    path = tmp_path / "huge.robotol.json"
    with open(path, "wb") as handle:
        handle.truncate(limits.MAX_PROJECT_BYTES + 1)  # sparse: nothing is written or read
    with pytest.raises(BoundedJSONError, match="huge.robotol.json: .* bytes, more than"):
        read_json(path)


@pytest.mark.parametrize(("body", "words"), [
    (b"[" + b"0," * (limits.MAX_JSON_VALUES + 1) + b"0]", "values, more than"),
    (b"[" + b"[]," * (limits.MAX_JSON_CONTAINERS // 2) + b"[]," * (limits.MAX_JSON_CONTAINERS // 2)
     + b"[]]", "objects and lists"),
])
def test_a_project_of_too_many_values_is_refused_before_parsing(tmp_path, body, words):
    path = tmp_path / "many.robotol.json"
    path.write_bytes(body)
    with pytest.raises(BoundedJSONError, match=words):
        read_json(path)


def test_a_project_too_large_to_open_again_is_never_saved(tmp_path, monkeypatch):
    from robotol.core.io.atomic_file import FileWriteError
    from robotol.core.io.project import save_project

    monkeypatch.setattr(limits, "MAX_JSON_VALUES", 50)
    target = tmp_path / "p.robotol.json"
    with pytest.raises(FileWriteError, match="could not be opened again"):
        save_project(load_sample("robot-a"), target)
    assert not target.exists()


def test_a_urdf_over_the_size_limit_is_refused_from_its_size(tmp_path):
    path = tmp_path / "huge.urdf"
    with open(path, "wb") as handle:
        handle.truncate(urdf.MAX_URDF_BYTES + 1)
    with pytest.raises(urdf.URDFError, match="bytes, more than a URDF file may have"):
        urdf.read_urdf(path)


def test_a_urdf_of_too_many_elements_is_refused_while_parsing(tmp_path):
    path = tmp_path / "links.urdf"
    path.write_bytes(b'<robot name="r">' + b"<link/>" * urdf.MAX_URDF_ELEMENTS + b"</robot>")
    with pytest.raises(urdf.URDFError, match=r"more than 100,000 XML elements"):
        urdf.read_urdf(path)


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("books25") / "robot-a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False)
    return path


def _with_parts(book: Path, out: Path, extra: dict[str, bytes], *, stored: bool = False) -> Path:
    with zipfile.ZipFile(book) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        for name, data in extra.items():
            dst.writestr(name, data, compress_type=zipfile.ZIP_STORED if stored else zipfile.ZIP_DEFLATED)
    return out


def test_too_many_parts_are_refused_before_parsing(book, tmp_path):
    extra = {f"xl/media/p{k}.bin": b"x" for k in range(importer.MAX_PARTS)}
    with pytest.raises(WorkbookError, match=r"parts in the package, more than the 500"):
        read_workbook(_with_parts(book, tmp_path / "parts.xlsx", extra))


def test_a_huge_shared_text_table_is_refused_before_parsing(book, tmp_path):
    """Stored, so the ratio rule cannot catch it: only the shared-strings limit does."""
    extra = {"xl/sharedStrings.xml": b" " * (importer.MAX_SHARED_STRINGS_BYTES + 1)}
    with pytest.raises(WorkbookError, match=r"shared text table \(xl/sharedStrings.xml\)"):
        read_workbook(_with_parts(book, tmp_path / "strings.xlsx", extra, stored=True))


def test_parts_read_whole_are_bounded_in_total(book, tmp_path, monkeypatch):
    monkeypatch.setattr(importer, "MAX_EAGER_BYTES", 2**20)
    extra = {f"xl/media/p{k}.bin": bytes(300_000) for k in range(4)}
    with pytest.raises(WorkbookError, match="other than worksheets unpack to"):
        read_workbook(_with_parts(book, tmp_path / "eager.xlsx", extra))


def test_a_worksheet_never_read_is_not_inflated(book, tmp_path, monkeypatch):
    """A large unread sheet part (a Combinations sheet) costs nothing: it is never inflated."""
    inflated: list[str] = []
    original = importer._inflate_with_cap
    monkeypatch.setattr(importer, "_inflate_with_cap",
                        lambda path, package, member: (inflated.append(member.filename),
                                                       original(path, package, member)))
    out = _with_parts(book, tmp_path / "unread.xlsx", {"xl/worksheets/unread.xml": bytes(2**20)})
    read_workbook(out)
    assert "xl/worksheets/unread.xml" not in inflated
    assert "xl/styles.xml" in inflated


# ---- Workbook failures inside openpyxl: the part, the sheet and the cell, in words


def _mutated(book: Path, out: Path, part: str, old: bytes, new: bytes) -> Path:
    with zipfile.ZipFile(book) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == part:
                assert old in data
                data = data.replace(old, new, 1)
            dst.writestr(item, data)
    return out


def _robot_part(book: Path) -> str:
    from openpyxl import load_workbook

    wb = load_workbook(book, read_only=True)
    try:
        return str(wb["Robot"]._worksheet_path).lstrip("/")
    finally:
        wb.close()


RAW_WORDS = ("IndexError", "list index out of range", "invalid literal", "expected <class", "KeyError")


def test_a_missing_shared_text_names_the_sheet_the_part_and_the_cell(book, tmp_path):
    part = _robot_part(book)
    bad = _mutated(book, tmp_path / "s.xlsx", part, b"</sheetData>",
                   b'<row r="90"><c r="C90" t="s"><v>99999</v></c></row></sheetData>')
    with pytest.raises(WorkbookError) as refused:
        read_workbook(bad)
    message = str(refused.value)
    assert f"sheet 'Robot' ({part})" in message
    assert "shared text" in message
    assert not any(word in message for word in RAW_WORDS), message


def test_a_non_numeric_style_attribute_names_the_part(book, tmp_path):
    bad = _mutated(book, tmp_path / "st.xlsx", "xl/styles.xml", b'numFmtId="', b'numFmtId="x')
    with pytest.raises(WorkbookError) as refused:
        read_workbook(bad)
    message = str(refused.value)
    assert "(part xl/styles.xml)" in message
    assert "whole number" in message
    assert not any(word in message for word in RAW_WORDS), message


def test_a_missing_relationship_is_said_in_words(book, tmp_path):
    bad = _mutated(book, tmp_path / "r.xlsx", "xl/workbook.xml", b'r:id="rId1"', b'r:id="rId99"')
    with pytest.raises(WorkbookError) as refused:
        read_workbook(bad)
    message = str(refused.value)
    assert "(part xl/workbook.xml)" in message
    assert "relationship 'rId99'" in message


@pytest.mark.parametrize(("exc", "words"), [
    (IndexError("list index out of range"), "does not exist"),
    (ValueError("invalid literal for int() with base 10: 'x'"), "not a whole number"),
    (TypeError("expected <class 'int'>"), "must be a whole number"),
    (KeyError("rId99"), "relationship 'rId99'"),
    (TypeError("Override.__init__() got an unexpected keyword argument 'Foo'"), "does not define ('Foo')"),
    (TypeError("Override.__init__() missing 1 required positional argument: 'PartName'"), "requires"),
    (ValueError("Value must be one of {'a', 'b'}"), "does not allow"),
])
def test_openpyxl_failures_are_said_in_user_words(exc, words):
    from robotol.core.io.excel.openpyxl_internals import failure_words

    said = failure_words(exc)
    assert words in said
    assert not any(raw in said for raw in (*RAW_WORDS, "__init__"))
