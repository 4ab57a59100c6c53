"""Fuzzed URDF files and stored results (issue 25): each loads completely or raises the domain error.

A URDF either imports into a project that saves and opens again, or raises ``URDFError``
naming the file; a project's ``"results"`` section either loads — and then every stored
allocation passes the same field checks a reader relies on, and saves and loads back equal —
or raises ``ProjectFileError`` naming the file. Nothing else, ever.
"""

from __future__ import annotations

import json
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotol.core.io.project import ProjectFileError, load_project, load_sample, save_project
from robotol.core.io.stored_results import (
    StoredResult,
    check_allocation_document,
    inputs_hash,
    load_project_and_results,
    save_project_with_results,
)
from robotol.core.io.urdf import URDFError, import_urdf, urdf_project

URDF = """<?xml version="1.0"?>
<robot name="fuzz">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0 0" rpy="1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1"/></joint>
  <joint name="flange" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/></joint>
</robot>
"""

#: Attribute values a hostile URDF may hold.
HOSTILE_ATTRIBUTES = st.sampled_from([
    "1e308", "-1e308", "1e-320", "nan", "inf", "-inf", "", "1 2", "1 2 3 4", "0 0 0", "x",
    "9" * 400, "1e308 1e308 1e308", "continuous", "floating", "planar", "mimic", "base", "l1",
])
MUTATIONS = st.sampled_from(["attribute", "drop-element", "duplicate-element", "byte", "cut"])


def _mutated_urdf(data: st.DataObject) -> bytes:
    text = URDF
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(MUTATIONS)
        if kind in ("attribute", "drop-element", "duplicate-element") and "<joint" not in text:
            kind = "byte"  # cut before anything to mutate: flip a byte instead
        if kind == "attribute":
            attributes = list(re.finditer(r'(\w+)="([^"]*)"', text))
            chosen = data.draw(st.sampled_from(attributes))
            text = text[:chosen.start(2)] + data.draw(HOSTILE_ATTRIBUTES) + text[chosen.end(2):]
        elif kind in ("drop-element", "duplicate-element"):
            elements = list(re.finditer(r"<(link|origin|axis|limit|parent|child)\b[^>]*/>", text))
            chosen = data.draw(st.sampled_from(elements))
            repeat = chosen.group(0) * (0 if kind == "drop-element" else 2)
            text = text[:chosen.start()] + repeat + text[chosen.end():]
        elif kind == "byte" and text:
            at = data.draw(st.integers(0, len(text) - 1))
            text = text[:at] + data.draw(st.sampled_from(["<", ">", "&", '"', "\x00", "é"])) + text[at + 1:]
        elif kind == "cut":
            text = text[:data.draw(st.integers(0, len(text)))]
    return text.encode("utf-8", "surrogatepass")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_urdf_imports_or_raises_the_domain_error(tmp_path, data):
    path = tmp_path / "fuzz.urdf"
    path.write_bytes(_mutated_urdf(data))
    try:
        imported = import_urdf(path, tip="tool")
    except URDFError as exc:
        refusal = str(exc)
        assert refusal.startswith(f"{path}: ")
        return
    project = urdf_project(imported, path.name)
    saved = tmp_path / "fuzz.robotol.json"
    save_project(project, saved)
    assert load_project(saved) == project


def test_the_healthy_urdf_really_imports(tmp_path):
    """The fuzzed file's origin imports, so the mutants test refusals, not a broken original."""
    path = tmp_path / "ok.urdf"
    path.write_text(URDF)
    imported = import_urdf(path)
    assert imported.joint_names == ("j1", "j2", "j3")


# ---- Stored results


@pytest.fixture(scope="module")
def stored_doc(tmp_path_factory) -> dict:
    """A project file with a real stored allocation (robot A, one pose, corners)."""
    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.model import RobotStudy

    project = load_sample("robot-a")
    study = RobotStudy(project.main.robot, project.main.radius, project.main.poses[:1])
    result = json.loads(json.dumps(allocate(study, levels=2).to_dict(), default=float))
    path = tmp_path_factory.mktemp("stored") / "p.robotol.json"
    stored = StoredResult("allocation", study.robot.name,
                          inputs_hash("allocation", project, study.robot.name), result)
    save_project_with_results(project, [stored], path)
    return json.loads(path.read_text())


HOSTILE_VALUES = st.one_of(
    st.none(), st.booleans(), st.text(max_size=6), st.integers(-(10**25), 10**25),
    st.sampled_from([1e308, -1e308, 1e-320, -0.0, 2**63, [], {}, [1, 2], {"a": 1}, "nan", "1"]),
    st.floats(allow_nan=False, allow_infinity=False),
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node[:3]):
            yield from _paths(value, (*prefix, index))


def _replaced(node, path, value):
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(node, dict):
        return {**node, head: _replaced(node[head], rest, value)}
    copy = list(node)
    copy[head] = _replaced(copy[head], rest, value)
    return copy


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_stored_results_load_or_raise_the_domain_error(tmp_path, stored_doc, data):
    section = stored_doc["results"]
    path_in_section = data.draw(st.sampled_from(list(_paths(section))))
    value = data.draw(HOSTILE_VALUES)
    doc = {**stored_doc, "results": _replaced(section, path_in_section, value)}
    path = tmp_path / "mutant.robotol.json"
    path.write_text(json.dumps(doc))
    try:
        project, results = load_project_and_results(path)
    except ProjectFileError as exc:
        refusal = str(exc)
        assert refusal.startswith(f"{path}: ")
        return
    for result in results:
        if result.kind in ("allocation", "auto-fix"):
            check_allocation_document(result.result, result.kind)  # what a reader relies on holds
    again = tmp_path / "again.robotol.json"
    save_project_with_results(project, results, again)
    assert load_project_and_results(again) == (project, results)


def test_dropped_stored_fields_are_refused(tmp_path, stored_doc):
    """Every key a reader takes from a stored allocation, removed, is refused by the loader."""
    result = stored_doc["results"]["items"][0]["result"]
    for key in ("check", "cost", "tolerances"):
        broken = json.loads(json.dumps(stored_doc))
        del broken["results"]["items"][0]["result"][key]
        path = tmp_path / f"no-{key}.robotol.json"
        path.write_text(json.dumps(broken))
        with pytest.raises(ProjectFileError, match=r'"results"\[0\]'):
            load_project_and_results(path)
    assert set(result) >= {"check", "cost", "tolerances", "groups"}
