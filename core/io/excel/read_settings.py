"""Reading the settings sheets of a workbook: Settings, Parameters and Delta.

Every problem is collected by the :class:`robotol.core.io.excel.reader.WorkbookReader`.
The Delta sheet's ``key | type | value`` rows are the inverse of
:func:`robotol.core.io.excel.tables.flatten_document`.
"""

from __future__ import annotations

import math
import re
from typing import Any

from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.excel.reader import ReadCell, WorkbookReader, shown
from robotol.core.io.excel.schema import (
    DELTA,
    PARAMETER_SETTINGS,
    SETTING_ROWS,
    SETTINGS,
    STATISTICS_ROWS,
    WORKBOOK_VERSION,
    normalise_label,
    parse_unit,
)
from robotol.core.model import (
    AllocationSettings,
    CheckSettings,
    SerialRobot,
    is_angular,
    parse_parameter_id,
)


def read_settings_sheet(reader: WorkbookReader) -> dict[str, object]:
    """The Settings sheet as ``{attribute path: value}`` (``name``, ``notes``, ``check.levels``, …)."""
    table = reader.table(SETTINGS, ["setting", "value"])
    assert table is not None
    keys = {normalise_label(label): (key, unit) for label, key, unit in SETTING_ROWS + STATISTICS_ROWS}
    names = {key: label for label, key, _ in SETTING_ROWS + STATISTICS_ROWS}
    found: dict[str, ReadCell] = {}
    units: dict[str, str] = {}
    for _, row in table.rows:
        label_cell = table.cell(row, "setting")
        if label_cell is None or label_cell.empty or not isinstance(label_cell.value, str):
            continue
        entry = keys.get(normalise_label(label_cell.value))
        value_cell = table.cell(row, "value")
        if entry is None or value_cell is None:
            continue
        found[entry[0]] = value_cell
        unit_cell = table.cell(row, "unit")
        has_unit = unit_cell is not None and not unit_cell.empty
        units[entry[0]] = str(unit_cell.value).strip() if has_unit else ""  # type: ignore[union-attr]
    values: dict[str, object] = {}
    version = reader.integer(found.get("version"), "workbook version", required=False)
    if version is not None and version > WORKBOOK_VERSION:
        reader.error(found["version"].where, f"written by a newer RoboTol (workbook version {version}, "
                                             f"this one reads up to {WORKBOOK_VERSION})")
    values["name"] = reader.text(found.get("name"), "project name", required=False) or "untitled"
    values["notes"] = reader.text(found.get("notes"), "notes", required=False) or ""
    for key in ("check.levels", "check.max_combinations", "allocation.divisions"):
        if key in found:
            v = reader.integer(found[key], names[key], required=False)
            if v is not None:
                values[key] = v
    for key in ("allocation.link_share", "allocation.cost_exponent"):
        if key in found:
            x = reader.number(found[key], names[key], required=False)
            if x is not None:
                values[key] = x
    if "allocation.link_grid" in found:
        cell = found["allocation.link_grid"]
        factor = 1.0
        try:
            unit = parse_unit(units.get("allocation.link_grid") or "mm", "length")
            factor = unit.length or 1.0
        except ValueError as exc:
            reader.error(cell.where, f"link grid unit {exc}")
        values["allocation.link_grid"] = reader.number(cell, "link grid", required=False, factor=factor)
    if "display.angle_unit" in found:
        cell = found["display.angle_unit"]
        text = reader.text(cell, "angle unit", required=False)
        if text is not None:
            angle_unit = {"°": "deg", "deg": "deg", "rad": "rad"}.get(text.strip().lower())
            if angle_unit is None:
                reader.error(cell.where, f"angle unit must be deg (or °) or rad, got {text!r}")
            else:
                values["display.angle_unit"] = angle_unit
    if "allocation.iso_grades" in found:
        v = reader.boolean(found["allocation.iso_grades"], "ISO grades")
        if v is not None:
            values["allocation.iso_grades"] = v
    if "allocation.encoder_counts" in found:
        cell = found["allocation.encoder_counts"]
        counts: list[int] = []
        if not cell.empty and reader.checked(cell):
            raw = cell.value
            parts = [raw] if isinstance(raw, (int, float)) and not isinstance(raw, bool) else \
                [p for p in re.split(r"[;,\s]+", str(raw).strip()) if p]
            for part in parts:
                try:
                    number = float(part)
                    if number != int(number) or number <= 0:
                        raise ValueError
                    counts.append(int(number))
                except ValueError:
                    reader.error(cell.where, f"encoder counts must be positive whole numbers separated "
                                             f"by commas, got {shown(raw)}")
                    break
        values["allocation.encoder_counts"] = tuple(counts)
    for key in ("statistics.link", "statistics.joint"):
        if key in found and not found[key].empty:
            text = reader.text(found[key], names[key], required=False)
            try:
                values[key] = ToleranceDistribution.from_text(text or "")
            except ValueError as exc:
                reader.error(found[key].where, f"{names[key]}: {exc}")
    if "statistics.target" in found:
        target = reader.number(found["statistics.target"], "yield target", required=False)
        if target is not None and not 0.5 <= target < 1.0:
            reader.error(found["statistics.target"].where, f"yield target must be at least 0.5 and below 1, "
                                                           f"got {target:g}")
        elif target is not None:
            values["statistics.target"] = target
    reader.raise_if_errors()
    _check_each_setting(reader, values, found, names)
    reader.raise_if_errors()
    return values


def _check_each_setting(reader: WorkbookReader, values: dict[str, Any], found: dict[str, ReadCell],
                        names: dict[str, str]) -> None:
    """Validate every check/allocation setting on its own, so an error names its cell and label."""
    for key, value in values.items():
        section, _, attribute = key.partition(".")
        if section not in ("check", "allocation") or key not in found:
            continue
        kind = CheckSettings if section == "check" else AllocationSettings
        try:
            kind(**{attribute: value})
        except (TypeError, ValueError) as exc:
            message = str(exc)
            # The model names its attribute (link_share): say the label instead.
            if not re.search(rf"\b{re.escape(names[key])}\b", message):
                message = re.sub(rf"\b{attribute}\b", names[key], message)
            reader.error(found[key].where, message)


def statistics_of(values: dict[str, Any]) -> StatisticalSettings:
    """The project's statistical settings from the Settings sheet's values (defaults when absent)."""
    default = StatisticalSettings()
    return StatisticalSettings(link=values.get("statistics.link", default.link),
                               joint=values.get("statistics.joint", default.joint),
                               target=values.get("statistics.target"))


def read_parameter_settings_sheet(
    reader: WorkbookReader, robot: SerialRobot | None
) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """The optional Parameters sheet: allocation weights and (tightest, loosest) bounds (mm, rad)."""
    table = reader.table(PARAMETER_SETTINGS, ["parameter"], required_sheet=False)
    if table is None:
        return {}, {}
    units = {label: reader.unit(table, label, "joint") for label in ("tightest", "loosest")}
    reader.raise_if_errors()
    weights: dict[str, float] = {}
    bounds: dict[str, tuple[float, float]] = {}
    for _, row in table.rows:
        cell = table.cell(row, "parameter")
        pid = reader.text(cell, "parameter")
        if pid is None:
            continue
        try:
            name, index = parse_parameter_id(pid)
            angular = is_angular(robot, pid) if robot is not None and index < robot.dof else (
                name in ("theta", "alpha", "beta", "q"))
        except ValueError as exc:
            assert cell is not None
            reader.error(cell.where, str(exc))
            continue
        weight = reader.number(table.cell(row, "weight c"), "weight c", required=False)
        if weight is not None:
            weights[pid] = weight
        pair: list[float | None] = []
        for label in ("tightest", "loosest"):
            c = table.cell(row, label)
            if c is None or c.empty:
                pair.append(None)
                continue
            factor = reader.factor(units[label], "angle" if angular else "length", c,
                                   table.columns[label].header)
            pair.append(reader.number(c, label, factor=factor))
        if pair[0] is not None and pair[1] is not None:
            bounds[pid] = (pair[0], pair[1])
        elif (pair[0] is None) != (pair[1] is None):
            assert cell is not None
            reader.error(cell.where, f"{pid}: give both the tightest and the loosest half-width, or neither")
    reader.raise_if_errors()
    return weights, bounds


_PATH_TOKEN = re.compile(r"\[(\d+)\]|\.?([^.\[\]]+)")


def read_delta_sheet(reader: WorkbookReader) -> object:
    """The optional Delta sheet rebuilt into the ``DeltaRobot.to_dict()`` document (None without it)."""
    table = reader.table(DELTA, ["key", "type", "value"], required_sheet=False)
    if table is None:
        return None
    root: object = None
    for _, row in table.rows:
        key_cell, type_cell, value_cell = (table.cell(row, x) for x in ("key", "type", "value"))
        key = reader.text(key_cell, "key", required=False) or ""
        kind = reader.choice(type_cell, "type", ("number", "text", "bool", "null", "list", "object"), "text")
        if kind == "number":
            unit_cell = table.cell(row, "unit")
            given = unit_cell is not None and not unit_cell.empty
            unit = str(unit_cell.value).strip().lower() if given else ""  # type: ignore[union-attr]
            if unit not in ("", "mm", "rad", "deg", "°"):
                assert unit_cell is not None
                reader.error(unit_cell.where, f"unit of {key} must be mm, rad or ° (deg) (or empty), "
                                              f"got {unit!r}")
            factor = math.pi / 180.0 if unit in ("deg", "°") else 1.0
            number = reader.number(value_cell, f"value of {key}", factor=factor)
            raw = getattr(value_cell, "value", None)
            value: object = number
            if number is not None and number.is_integer() and isinstance(raw, int):
                value = int(number)
        elif kind == "text":
            value = reader.text(value_cell, f"value of {key}", required=False) or ""
        elif kind == "bool":
            value = reader.boolean(value_cell, f"value of {key}")
        else:
            value = {"null": None, "list": [], "object": {}}[kind]
        tokens = [(int(i) if i else n) for i, n in _PATH_TOKEN.findall(key)] if key else []
        try:
            root = _insert(root, tokens, value)
        except (TypeError, IndexError, ValueError):
            assert key_cell is not None
            reader.error(key_cell.where, f"key path {key!r} does not fit the keys before it")
    reader.raise_if_errors()
    return root


def _insert(node: object, tokens: list[object], value: object) -> object:
    if not tokens:
        return value
    head, rest = tokens[0], tokens[1:]
    if isinstance(head, int):
        node = [] if node is None else node
        if not isinstance(node, list) or head > len(node):
            raise ValueError
        if head == len(node):
            node.append(None)
        node[head] = _insert(node[head], rest, value)
    else:
        node = {} if node is None else node
        if not isinstance(node, dict):
            raise ValueError
        node[head] = _insert(node.get(head), rest, value)
    return node
