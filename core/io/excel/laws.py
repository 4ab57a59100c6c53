"""The ``laws`` column of the robot sheets: per-parameter laws of statistical tolerancing (issue 28).

The project's laws are set per kind on the Settings sheet (``link law``, ``joint law``); a
parameter that overrides its kind's law (:attr:`StatisticalSettings.parameters`) is listed in
the ``laws`` cell of its joint's row as ``"d1: uniform; q1: normal k=4"`` (the laws in the
Settings cells' syntax, :meth:`ToleranceDistribution.to_text`; a bare ``"d: uniform"`` is the
row's joint). The overrides belong to the project, keyed by parameter id: the exporter repeats
them on every robot's row of that joint, and the importer refuses two different laws for one id
(naming both cells). On the Chain robot sheet only the joint variable ``q`` takes a law (the
project file's overrides are for D-H parameters and joint variables).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.excel.reader import ReadCell, WorkbookReader, shown
from robotol.core.io.excel.schema import LAWS

#: The Chain robot sheet's parameters that take a law in the ``laws`` column.
CHAIN_LAWS = ("q",)

#: A law read from a ``laws`` cell and the cell it came from, by parameter id.
ReadLaws = dict[str, tuple[ToleranceDistribution, str]]


def laws_text(statistics: StatisticalSettings, number: int, names: Sequence[str]) -> str | None:
    """The ``laws`` cell of joint ``number`` (the overrides of its ``names``), None without any."""
    parts = [f"{name}{number}: {statistics.parameters[f'{name}{number}'].to_text()}"
             for name in names if f"{name}{number}" in statistics.parameters]
    return "; ".join(parts) or None


def read_laws(reader: WorkbookReader, cell: ReadCell | None, robot: str, number: int,
              names: Sequence[str]) -> ReadLaws:
    """The laws of one row's ``laws`` cell (errors, collected by ``reader``, name the cell)."""
    text = reader.text(cell, LAWS, required=False)
    if not text:
        return {}
    assert cell is not None  # the text was read from it
    out: ReadLaws = {}
    prefix = f"robot {robot!r} joint {number}: laws"
    for part in text.split(";"):
        if not part.strip():
            continue
        name, colon, law_text = part.partition(":")
        match = re.fullmatch(r"\s*([a-z]+)([0-9]*)\s*", name.lower())
        if not colon or match is None:
            reader.error(cell.where, f"{prefix}: expected 'parameter: law' entries separated by ';' "
                                     f"such as '{names[-1]}{number}: uniform', got {shown(part.strip())}")
            continue
        base, digits = match.groups()
        if base not in names or (digits and int(digits) != number):
            allowed = ", ".join(f"{n}{number}" for n in names)
            reader.error(cell.where, f"{prefix}: {shown(name.strip())} is not a parameter of this joint "
                                     f"(one of {allowed})")
            continue
        pid = f"{base}{number}"
        try:
            law = ToleranceDistribution.from_text(law_text)
        except ValueError as exc:
            reader.error(cell.where, f"{prefix}: {pid}: {exc}")
            continue
        if pid in out:
            reader.error(cell.where, f"{prefix}: {pid} is given twice")
            continue
        out[pid] = (law, cell.where)
    return out


def merge_laws(reader: WorkbookReader, per_robot: Sequence[Mapping[str, tuple[ToleranceDistribution, str]]]
               ) -> dict[str, ToleranceDistribution]:
    """The project's overrides from every robot's ``laws`` cells; a conflict names both cells."""
    merged: ReadLaws = {}
    for laws in per_robot:
        for pid, (law, where) in laws.items():
            if pid in merged and merged[pid][0] != law:
                other, other_where = merged[pid]
                reader.error(where, f"laws: {pid} is {law.to_text()!r} here but {other.to_text()!r} at "
                                    f"{other_where}; a parameter's law is the project's, give it once "
                                    f"(or the same on every robot)")
                continue
            merged.setdefault(pid, (law, where))
    return {pid: law for pid, (law, _) in merged.items()}
