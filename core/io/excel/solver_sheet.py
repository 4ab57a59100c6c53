"""The Solver-ready sheet: the first allocation as live formulas for Excel Solver (GRG Nonlinear).

The serial paper solved its first allocation (Eqs. 3 and 4) with Excel Solver's
GRG Nonlinear. This sheet poses that problem in linearised form so a designer
can run Solver on it and import the answer back:

* **variables**: one half-width ``h_k`` per toleranced parameter (the project's
  angle unit ° or rad, or mm; the unit row says which; ``rad per unit`` converts
  to RoboTol's units, so the formulas hold in either angle unit);
* **linearised worst-case error** per survey pose and direction ``x, y, z``
  and per group (links: ``theta d a alpha beta``; joints: ``q``), as formulas
  ``e = Σ_k |J_k| · f_k · h_k`` over the entries of the parameter Jacobian
  ``J = ∂P/∂p`` written as numbers (:func:`robotol.core.serial.kinematics.parameter_jacobian`
  at each pose, mm per mm or mm per rad) — the ``per_axis`` bound of
  :func:`robotol.core.serial.linear_bounds.linear_bounds` for symmetric tolerances;
* **constraints**: at every pose, the norm of the link group's per-axis
  errors ``≤ link_share · r`` (Eq. 3) and of the joint group's
  ``≤ (1 − link_share) · r`` (Eq. 4), and the bounds on ``h``;
* **objective**: the cost ``Σ c · size^k / t`` of :mod:`robotol.core.allocation.cost` (parallel
  paper Eq. 20 form): ``c`` the weight, ``size`` the nominal length (at least
  1 mm; the robot's reference length L for an angle), ``t`` the width
  ``2 h`` (for an angle the arc ``2 h L`` it sweeps at L) — so the objective
  equals :func:`robotol.core.allocation.cost.tolerance_cost` of the variables;
* the constraint norms equal :func:`robotol.core.allocation.first_allocation.surrogate_worst_case`, the
  constraint :func:`robotol.core.allocation.first_allocation.allocate` itself solves with GRG.

A note cell at the top names the objective, the variable cells and the
constraints. :func:`read_solver_sheet` (via
:func:`robotol.core.io.excel.importer.read_workbook` with ``solver=True``) reads the
variable cells back as symmetric tolerances.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from robotol.core.io.excel.reader import ReadAborted, ReadCell, WorkbookReader, shown
from robotol.core.io.excel.schema import (
    ANGLE_UNITS,
    LENGTH_UNITS,
    SOLVER,
    SOLVER_PARAMETER_LABEL,
    SOLVER_UNIT_LABEL,
    SOLVER_VARIABLE_LABEL,
    Column,
    angle_factor,
    normalise_label,
)
from robotol.core.io.excel.tables import Converted
from robotol.core.model import (
    AllocationSettings,
    Project,
    SerialRobot,
    Tolerance,
    is_angular,
    parse_parameter_id,
)
from robotol.core.units import angle_symbol, to_shown, tolerance_text

if TYPE_CHECKING:
    from openpyxl.cell.cell import Cell

    from robotol.core.io.excel.openpyxl_internals import WriteOnlyWorksheet
    from robotol.core.io.excel.writer import WorkbookWriter

#: Row numbers of the Solver sheet's fixed block (1-based): a title, the step list, the model.
ROW_TITLE = 1
ROW_FIRST_STEP = 2
ROW_ROBOT = 9
ROW_PARAMETER = 10
ROW_GROUP = 11
ROW_UNIT = 12
ROW_FACTOR = 13
ROW_VARIABLE = 14
ROW_LOWER = 15
ROW_UPPER = 16
ROW_WEIGHT = 17
ROW_SIZE = 18
ROW_ARC = 19
ROW_COST_TERM = 20
ROW_COST = 21
ROW_EXPONENT = 22
ROW_RADIUS = 23
ROW_SHARE = 24
ROW_LINK_LIMIT = 25
ROW_JOINT_LIMIT = 26
ROW_JACOBIAN_HEADER = 28
FIRST_PARAMETER_COLUMN = 3  # column C

#: Excel Solver's encodings in its hidden ``solver_*`` names (as Excel writes them).
SOLVER_MINIMISE = 2          # solver_typ: 1 max, 2 min, 3 value of
SOLVER_GRG_NONLINEAR = 1     # solver_eng: 1 GRG Nonlinear, 2 Simplex LP, 3 Evolutionary
SOLVER_LE, SOLVER_GE = 1, 3  # solver_relN: 1 <=, 2 =, 3 >=, 4 int, 5 bin, 6 dif

#: Solver's options as Excel writes them (defaults, central derivatives, automatic scaling).
SOLVER_OPTIONS: dict[str, str] = {
    "solver_eng": str(SOLVER_GRG_NONLINEAR), "solver_neg": "1", "solver_ver": "3",
    "solver_cvg": "0.0001", "solver_pre": "0.000001", "solver_drv": "2", "solver_scl": "1",
    "solver_itr": "2147483647", "solver_tim": "2147483647", "solver_est": "1", "solver_nwt": "1",
    "solver_msl": "2", "solver_ssz": "100", "solver_rsd": "0", "solver_mrt": "0.075",
    "solver_mni": "30", "solver_rbv": "1", "solver_sho": "2", "solver_lin": "2", "solver_rlx": "2",
    "solver_tol": "0.01", "solver_mip": "2147483647", "solver_nod": "2147483647",
}

#: Fills of Solver's cells: the variables (an input: yellow) and the objective (green).
VARIABLE_FILL = "FFF2CC"
OBJECTIVE_FILL = "C6EFCE"
SOLVER_NUMBER_FORMAT = "0.000000"
_H = Column("h", number_format=SOLVER_NUMBER_FORMAT)


def solver_parameters(
    robot: SerialRobot, tolerances: Mapping[str, Sequence[float]] | None, settings: AllocationSettings
) -> dict[str, float]:
    """Half-width of each variable, mm or rad.

    The allocation's, else the robot's tolerances, else every parameter of
    :func:`robotol.core.allocation.first_allocation.parameter_groups` at 0.01 mm / 0.0001 rad
    (clipped to its bounds).
    """
    from robotol.core.allocation.first_allocation import parameter_bounds, parameter_groups

    if tolerances:
        return {pid: 0.5 * (float(up) - float(lo)) for pid, (lo, up) in tolerances.items()}
    current = robot.tolerances()
    if current:
        return {pid: tol.half_width for pid, tol in current.items()}
    links, joints = parameter_groups(robot)
    start: dict[str, float] = {}
    for pid in (*links, *joints):
        tight, loose = parameter_bounds(robot, pid, settings)
        start[pid] = min(loose, max(tight, 1e-4 if is_angular(robot, pid) else 0.01))
    return start


def is_joint_group(pid: str) -> bool:
    """True for the joint-variable group of Eq. 4 (``q``); the rest is the link group (Eq. 3)."""
    return parse_parameter_id(pid)[0] == "q"


def write_solver_sheet(
    book: WorkbookWriter, project: Project, tolerances: Mapping[str, Sequence[float]] | None
) -> str:
    """Append the Solver sheet of the main robot to ``book``; returns its title.

    The model is also stored as the sheet's hidden ``solver_*`` names, so Excel's Solver
    opens pre-filled, and every formula carries its value (mm, the cost) as computed here.
    """
    from openpyxl.utils import get_column_letter

    study = project.main
    robot = study.robot
    settings = project.allocation
    half = solver_parameters(robot, tolerances, settings)
    pids = list(half)
    n = len(pids)
    letters = [get_column_letter(FIRST_PARAMETER_COLUMN + k) for k in range(n)]
    jac = parameter_jacobian_of(robot, study.poses, pids)  # (m, 3, n)
    m = len(study.poses)
    angular = [is_angular(robot, pid) for pid in pids]
    layout = _Layout(n, m, letters)
    ws = book.create(SOLVER)
    ws.column_dimensions["A"].width = 26
    ws.column_dimensions["B"].width = 16
    for letter in letters:
        ws.column_dimensions[letter].width = 13
    for letter in layout.errors:
        ws.column_dimensions[letter].width = 15
    ws.freeze_panes = f"C{ROW_PARAMETER + 1}"
    width = 26 + 16 + 13 * len(letters) + 15 * len(layout.errors)
    book.print_wide(ws, width, 26 + 16, 2)  # labels and values repeated on every printed page
    model = _SolverModel(book, ws, project, half, jac, angular, layout)
    model.write()
    # What both sides held at export: a later import tells Solver's answer from an edited sheet.
    book.solver_base = {"robot": robot.name,
                        "h": {pid: [repr(float(half[pid])), repr(float(robot.tolerance(pid).half_width))]
                              for pid in pids}}
    book.add_cached_values(str(ws.title), model.cached)
    _define_solver_names(ws, layout, has_links=bool(model.link_cols), has_joints=bool(model.joint_cols))
    return str(ws.title)


def parameter_jacobian_of(robot: SerialRobot, poses: Sequence[Sequence[float]], pids: Sequence[str],
                          ) -> np.ndarray:
    """``∂P/∂p`` at every pose, shape (m, 3, n), mm per mm or mm per rad."""
    from robotol.core.serial.kinematics import parameter_jacobian

    return parameter_jacobian(robot, np.asarray(poses, dtype=float), list(pids))


class _Layout:
    """Cell addresses of the Solver sheet for n parameters and m poses."""

    def __init__(self, n: int, m: int, letters: list[str]) -> None:
        from openpyxl.utils import get_column_letter

        self.letters = letters
        self.first, self.last = letters[0], letters[-1]
        error_col = FIRST_PARAMETER_COLUMN + n  # link error, then joint, then total
        self.errors = tuple(get_column_letter(error_col + i) for i in range(3))
        self.first_j = ROW_JACOBIAN_HEADER + 1
        self.last_j = ROW_JACOBIAN_HEADER + 3 * m
        self.norm_header = self.last_j + 2
        self.first_norm, self.last_norm = self.norm_header + 1, self.norm_header + m

    def row_range(self, row: int) -> str:
        return f"${self.first}${row}:${self.last}${row}"

    def norm_range(self, column: str) -> str:
        return f"${column}${self.first_norm}:${column}${self.last_norm}"


def solver_steps(layout: _Layout) -> list[str]:
    """The short step list written on the sheet (one line a row)."""
    variables = layout.row_range(ROW_VARIABLE)
    return [
        "1. Data > Solver (once: File > Options > Add-ins > Solver Add-in). The model below is pre-loaded.",
        f"2. Set Objective: $B${ROW_COST} (cost, green), To: Min.",
        f"3. By Changing Variable Cells: {variables} (half-widths h, yellow; unit in row {ROW_UNIT}).",
        f"4. Subject to: h between rows {ROW_LOWER}-{ROW_UPPER}; link norms {layout.norm_range('B')} <= "
        f"{layout.norm_range('C')} (Eq. 3); joint norms {layout.norm_range('D')} <= "
        f"{layout.norm_range('E')} (Eq. 4).",
        "5. Solving method: GRG Nonlinear. Solve, Keep Solver Solution, save the workbook.",
        "6. robotol import BOOK.xlsx --solver [--round] -o OUT.robotol.json",
    ]


def _define_solver_names(ws: WriteOnlyWorksheet, layout: _Layout, *, has_links: bool,
                         has_joints: bool) -> None:
    """Excel Solver's model as the sheet's hidden ``solver_*`` names (Excel keeps them per sheet)."""
    import re

    from openpyxl.utils import quote_sheetname
    from openpyxl.workbook.defined_name import DefinedName

    plain = re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ws.title)
    sheet = (ws.title if plain else quote_sheetname(ws.title)) + "!"
    variables = sheet + layout.row_range(ROW_VARIABLE)
    constraints = [
        (variables, SOLVER_GE, sheet + layout.row_range(ROW_LOWER)),
        (variables, SOLVER_LE, sheet + layout.row_range(ROW_UPPER)),
    ]
    if has_links:
        constraints.append((sheet + layout.norm_range("B"), SOLVER_LE, sheet + layout.norm_range("C")))
    if has_joints:
        constraints.append((sheet + layout.norm_range("D"), SOLVER_LE, sheet + layout.norm_range("E")))
    names = {"solver_opt": f"{sheet}$B${ROW_COST}", "solver_typ": str(SOLVER_MINIMISE), "solver_val": "0",
             "solver_adj": variables, "solver_num": str(len(constraints))}
    for k, (lhs, rel, rhs) in enumerate(constraints, start=1):
        names[f"solver_lhs{k}"] = lhs
        names[f"solver_rel{k}"] = str(rel)
        names[f"solver_rhs{k}"] = rhs
    names.update(SOLVER_OPTIONS)
    for name, value in names.items():
        ws.defined_names[name] = DefinedName(name, attr_text=value, hidden=True)


class _SolverModel:
    """Writes the Solver sheet's rows and collects each formula cell's value (``cached``)."""

    def __init__(self, book: WorkbookWriter, ws: WriteOnlyWorksheet, project: Project, half: dict[str, float],
                 jac: np.ndarray, angular: list[bool], layout: _Layout) -> None:
        self.book, self.ws, self.layout = book, ws, layout
        self.study, self.settings = project.main, project.allocation
        self.pids = list(half)
        self.half, self.jac, self.angular = half, jac, angular
        #: Unit of the angular variables (``"deg"`` or ``"rad"``) and rad per shown unit of each.
        self.angle_unit = book.angle_unit
        self.factors = [angle_factor(self.angle_unit) if a else 1.0 for a in angular]
        self.link_cols = [k for k, pid in enumerate(self.pids) if not is_joint_group(pid)]
        self.joint_cols = [k for k, pid in enumerate(self.pids) if is_joint_group(pid)]
        #: Value of every formula cell, by coordinate.
        self.cached: dict[str, float] = {}
        #: Rows appended so far (the row being built is the next one).
        self.row = 0

    # ---- cells

    def _number(self, value: float, fmt: str | None = SOLVER_NUMBER_FORMAT) -> Cell:
        return self.book.number(self.ws, value, fmt)

    def _formula(self, column: str, text: str, value: float, fill: str | None = None) -> Cell:
        from openpyxl.cell import WriteOnlyCell
        from openpyxl.styles import Font, PatternFill

        cell = WriteOnlyCell(self.ws, value=text)
        cell.number_format = SOLVER_NUMBER_FORMAT
        if fill:
            cell.fill = PatternFill("solid", fgColor=fill)
            cell.font = Font(name=self.book.font_name, bold=True)
        self.cached[f"{column}{self.row + 1}"] = float(value)  # on the row being built
        return cell

    def _append(self, cells: Sequence[object]) -> None:
        self.ws.append(cells)
        self.row += 1

    def _label_row(self, label: str, values: Sequence[object]) -> None:
        self._append([self.book.text(self.ws, label), None, *values])

    def _shown(self, value: float, k: int) -> Converted | float:
        return Converted(self._shown_value(value, k), value, self.factors[k]) if self.angular[k] else value

    def _shown_value(self, value: float, k: int) -> float:
        return to_shown(value, self.angular[k], self.angle_unit)

    # ---- rows

    def write(self) -> None:
        from openpyxl.styles import Border, PatternFill, Side

        from robotol.core.allocation.cost import parameter_size, reference_length
        from robotol.core.allocation.first_allocation import parameter_bounds

        book, ws, lay = self.book, self.ws, self.layout
        robot, pids, n = self.study.robot, self.pids, len(self.pids)
        self._append([book.text(ws, f"Excel Solver (GRG Nonlinear): first allocation of robot {robot.name!r} "
                                    "(serial paper Eqs. 3-4, linearised)", book.title_font)])
        for step in solver_steps(lay):
            self._append([book.text(ws, step)])
        self._append([])
        self._append([book.text(ws, "robot"), book.text(ws, robot.name)])
        self._label_row(SOLVER_PARAMETER_LABEL, [book.header(ws, pid) for pid in pids])
        self._label_row("group", [book.text(ws, "joint (Eq. 4)" if is_joint_group(p) else "link (Eq. 3)")
                                  for p in pids])
        symbol = angle_symbol(self.angle_unit)
        self._label_row(SOLVER_UNIT_LABEL, [book.text(ws, symbol if a else "mm") for a in self.angular])
        self._label_row("rad per unit", [self._number(f, "0.000000000") for f in self.factors])
        variable_fill = PatternFill("solid", fgColor=VARIABLE_FILL)
        thin = Side(style="thin", color="7F6000")
        variables = []
        for k, p in enumerate(pids):
            cell = book.value_cell(ws, self._shown(self.half[p], k), _H,
                                   lambda k=k: f"{lay.letters[k]}{ROW_VARIABLE}")
            cell.fill = variable_fill
            cell.border = Border(left=thin, right=thin, top=thin, bottom=thin)
            variables.append(cell)
        self._label_row(SOLVER_VARIABLE_LABEL, variables)
        lower, upper = [], []
        for k, pid in enumerate(pids):
            tight, loose = parameter_bounds(robot, pid, self.settings)
            lower.append(book.value_cell(ws, self._shown(tight, k), _H, None))
            upper.append(book.value_cell(ws, self._shown(loose, k), _H, None))
        self._label_row("lower bound", lower)
        self._label_row("upper bound", upper)
        weights = [float(self.settings.weights.get(p, 1.0)) for p in pids]
        sizes = [float(parameter_size(robot, p)) for p in pids]
        length = reference_length(robot)
        arcs = [float(length) if a else 1.0 for a in self.angular]
        self._label_row("weight c", [self._number(w) for w in weights])
        self._label_row("size [mm]", [self._number(v) for v in sizes])
        self._label_row("arc [mm per rad or mm]", [self._number(v) for v in arcs])
        exponent = float(self.settings.cost_exponent)
        terms = []
        cells = []
        for k, x in enumerate(lay.letters):
            h = self._shown_value(self.half[pids[k]], k)
            term = weights[k] * sizes[k] ** exponent / (2 * h * self.factors[k] * arcs[k])
            terms.append(term)
            cells.append(self._formula(x, f"={x}{ROW_WEIGHT}*{x}{ROW_SIZE}^$B${ROW_EXPONENT}"
                                          f"/(2*{x}{ROW_VARIABLE}*{x}{ROW_FACTOR}*{x}{ROW_ARC})", term))
        self._label_row("cost term c*size^k/t", cells)
        cost = self._formula("B", f"=SUM({lay.first}{ROW_COST_TERM}:{lay.last}{ROW_COST_TERM})",
                             math.fsum(terms), OBJECTIVE_FILL)
        self._append([book.text(ws, "cost (objective)"), cost])
        radius, share = float(self.study.radius), float(self.settings.link_share)
        self._append([book.text(ws, "cost exponent k"), self._number(exponent)])
        self._append([book.text(ws, "radius r [mm]"), self._number(radius)])
        self._append([book.text(ws, "link share"), self._number(share)])
        link_limit, joint_limit = radius * share, radius * (1 - share)
        cell = self._formula("B", f"=$B${ROW_RADIUS}*$B${ROW_SHARE}", link_limit)
        self._append([book.text(ws, "link limit [mm]"), cell])
        cell = self._formula("B", f"=$B${ROW_RADIUS}*(1-$B${ROW_SHARE})", joint_limit)
        self._append([book.text(ws, "joint limit [mm]"), cell])
        self._append([])
        self._write_jacobian(n, link_limit, joint_limit)

    def _group_sum(self, p: int, axis: int, cols: list[int]) -> tuple[str, float]:
        lay = self.layout
        if not cols:
            return "=0", 0.0
        row = self.row + 1
        text = "=" + "+".join(f"ABS({lay.letters[k]}{row})*{lay.letters[k]}${ROW_FACTOR}*"
                              f"{lay.letters[k]}${ROW_VARIABLE}" for k in cols)
        value = 0.0
        for k in cols:
            value += abs(float(self.jac[p, axis, k])) * self.factors[k] * \
                self._shown_value(self.half[self.pids[k]], k)
        return text, value

    def _write_jacobian(self, n: int, link_limit: float, joint_limit: float) -> None:
        book, ws, lay = self.book, self.ws, self.layout
        el, ej, et = lay.errors
        units = ["mm/rad" if a else "mm/mm" for a in self.angular]
        ws.row_dimensions[self.row + 1].height = 30
        self._append([book.header(ws, "pose"), book.header(ws, "direction")]
                     + [book.header(ws, f"J {pid} [{u}]") for pid, u in zip(self.pids, units, strict=True)]
                     + [book.header(ws, "link error [mm]"), book.header(ws, "joint error [mm]"),
                        book.header(ws, "total error [mm]")])
        m = self.jac.shape[0]
        errors = np.zeros((m, 3, 3))
        for p in range(m):
            for axis, direction in enumerate("xyz"):
                link_text, link = self._group_sum(p, axis, self.link_cols)
                joint_text, joint = self._group_sum(p, axis, self.joint_cols)
                errors[p, axis] = (link, joint, link + joint)
                cells = [self._formula(el, link_text, link), self._formula(ej, joint_text, joint),
                         self._formula(et, f"={el}{self.row + 1}+{ej}{self.row + 1}", link + joint)]
                self._append([self._number(p + 1, "0"), book.text(ws, direction)]
                             + [self._number(float(v)) for v in self.jac[p, axis]] + cells)
        self._append([])
        ws.row_dimensions[self.row + 1].height = 30
        self._append([book.header(ws, "pose"), book.header(ws, "link error norm [mm]"),
                      book.header(ws, "link limit [mm]"), book.header(ws, "joint error norm [mm]"),
                      book.header(ws, "joint limit [mm]"), book.header(ws, "total error norm [mm]")])
        for p in range(m):
            r0, r1 = lay.first_j + 3 * p, lay.first_j + 3 * p + 2
            norms = [math.sqrt(float(np.sum(errors[p, :, g] ** 2))) for g in range(3)]
            cells = [self._number(p + 1, "0"),
                     self._formula("B", f"=SQRT(SUMSQ({el}{r0}:{el}{r1}))", norms[0]),
                     self._formula("C", f"=$B${ROW_LINK_LIMIT}", link_limit),
                     self._formula("D", f"=SQRT(SUMSQ({ej}{r0}:{ej}{r1}))", norms[1]),
                     self._formula("E", f"=$B${ROW_JOINT_LIMIT}", joint_limit),
                     self._formula("F", f"=SQRT(SUMSQ({et}{r0}:{et}{r1}))", norms[2])]
            self._append(cells)


def read_solver_sheet(reader: WorkbookReader, found_at: dict[str, str] | None = None
                      ) -> tuple[str | None, dict[str, float]]:
    """The robot the Solver sheet names and its variable cells as half-widths (mm, rad).

    Rows are found by their label in column A; each parameter's unit row converts
    its half-width (°, deg, rad, mm or m). ``found_at``, if given, receives where each was read.
    """
    if not reader.has_sheet(SOLVER):
        reader.error(SOLVER, "the workbook has no Solver sheet to import")
        raise ReadAborted
    rows: dict[str, list[ReadCell]] = {}
    for _, cells in reader.rows(SOLVER):
        if cells and isinstance(cells[0].value, str):
            rows.setdefault(normalise_label(cells[0].value), cells)
    needed = (SOLVER_PARAMETER_LABEL, SOLVER_UNIT_LABEL, SOLVER_VARIABLE_LABEL)
    for label in needed:
        if label not in rows:
            reader.error(SOLVER, f"no row labelled {label!r} in column A")
    reader.raise_if_errors()
    robot_row = rows.get("robot")
    robot_name = None
    if robot_row and len(robot_row) > 1:
        robot_name = reader.text(robot_row[1], "robot", required=False)
    params, units, values = (rows[label] for label in needed)
    tolerances: dict[str, float] = {}
    for k in range(2, len(params)):
        pid = reader.text(params[k], "parameter", required=False)
        if pid is None:
            continue
        try:
            parse_parameter_id(pid)
        except ValueError as exc:
            reader.error(params[k].where, str(exc))
            continue
        unit_cell = units[k] if k < len(units) else None
        unit_text = reader.text(unit_cell, "unit") if unit_cell is not None else None
        factor = 1.0
        if unit_text is not None:
            key = unit_text.strip().lower()
            table = {**ANGLE_UNITS, **LENGTH_UNITS}
            if key not in table:
                assert unit_cell is not None
                reader.error(unit_cell.where, f"unit must be °, deg, rad, mm or m, got {unit_text!r}")
                continue
            factor = table[key]
        cell = values[k] if k < len(values) else None
        half = reader.number(cell, f"half-width of {pid}", factor=factor)
        if half is None:
            continue
        if half < 0:
            assert cell is not None
            reader.error(cell.where, f"half-width of {pid} must be >= 0, got {shown(cell.value)}")
            continue
        tolerances[pid] = half
        if found_at is not None and cell is not None:
            found_at[pid] = cell.where
    reader.raise_if_errors()
    return robot_name, tolerances


#: Two half-widths this close (relative) are the same value: a degree ↔ radian round trip.
SAME_VALUE = 1e-12
#: Which side wins a conflict between the Solver sheet and the tolerance sheet.
PREFER = ("solver", "sheet")


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= SAME_VALUE * max(abs(a), abs(b))


@dataclass(frozen=True)
class SolverConflict:
    """A parameter whose tolerance sheet was edited since export and disagrees with the Solver sheet.

    ``sheet_cell`` (``Robot!H3:I3``) holds ``sheet`` (mm, rad); ``solver_cell`` (``Solver!C8``)
    holds the half-width ``solver`` (mm, rad).
    """

    parameter: str
    sheet_cell: str
    solver_cell: str
    sheet: Tolerance
    solver: float

    def text(self, robot: SerialRobot, angle_unit: str = "deg") -> str:
        """``d1: Robot!H3:I3 says ±0.12 mm, Solver!C8 says ±0.15 mm``."""
        return (f"{self.parameter}: {self.sheet_cell or 'the tolerance sheet'} says "
                f"{_shown_tolerance(robot, self.parameter, self.sheet, angle_unit)}, "
                f"{self.solver_cell or 'the Solver sheet'} says "
                f"{_shown_tolerance(robot, self.parameter, Tolerance.symmetric(self.solver), angle_unit)}")


def solver_conflicts(robot: SerialRobot, halves: Mapping[str, float],
                     base: Mapping[str, tuple[float, float]] | None, *,
                     sheet_cells: Mapping[str, str] | None = None,
                     solver_cells: Mapping[str, str] | None = None) -> list[SolverConflict]:
    """The parameters on which the tolerance sheets and the Solver sheet disagree, cell by cell.

    ``base`` is what both held at export (Solver's h, the sheet's half-width). A sheet left as
    exported is no conflict: Solver's answer is the news. A sheet edited since (or any sheet, when
    the workbook has no record of its export) that disagrees with Solver's h is one.
    """
    out = []
    for pid, h in halves.items():
        current = robot.tolerance(pid)
        if _same(h, current.half_width):
            continue
        exported = (base or {}).get(pid)
        if exported is not None and _same(current.half_width, exported[1]):
            continue  # the sheet is as exported: Solver moved
        out.append(SolverConflict(pid, (sheet_cells or {}).get(pid, ""), (solver_cells or {}).get(pid, ""),
                                  current, h))
    return out


def solver_tolerances(
    robot: SerialRobot, halves: Mapping[str, float], settings: AllocationSettings, *,
    round_values: bool = False, angle_unit: str = "deg",
    conflicts: Sequence[SolverConflict] = (), prefer: str | None = None,
) -> tuple[dict[str, Tolerance], list[str]]:
    """Solver's half-widths (mm, rad) as the robot's tolerances, and a line for each change.

    A tolerance that was asymmetric keeps its shape: both deviations scale by
    ``h / (its half-width)`` (−0.05/+0.15 with h = 0.05 becomes −0.025/+0.075), so a
    one-sided band stays one-sided. A Solver value equal to the project's (to the last bits of
    a degree ↔ radian round trip) keeps the project's tolerance bit for bit and is not rounded.
    ``round_values`` rounds each h that differs toward tighter onto the project's settings: a
    joint's onto the loosest encoder resolution 2π/N not above it (``encoder_counts``),
    a length onto an ISO 286 grade (``iso_grades``) or down to ``link_grid``; each line names
    the rounding. ``conflicts`` (:func:`solver_conflicts`) are settled by ``prefer``:
    ``"sheet"`` keeps the tolerance sheet's value, ``"solver"`` takes Solver's (the line says so).
    The lines show angles in ``angle_unit``.
    """
    if conflicts and prefer not in PREFER:
        raise ValueError(f"prefer must be one of {', '.join(PREFER)} to settle a conflict, got {prefer!r}")
    conflicting = {c.parameter: c for c in conflicts}
    out: dict[str, Tolerance] = {}
    changes: list[str] = []
    for pid, h in halves.items():
        current = robot.tolerance(pid)
        conflict = conflicting.get(pid)
        if _same(h, current.half_width) or (conflict is not None and prefer == "sheet"):
            out[pid] = current                                # untouched: bit-identical
            continue
        note = f"the Solver sheet wins over {conflict.sheet_cell or 'the tolerance sheet'}" \
            if conflict is not None else ""
        if round_values:
            raw = h
            h, rounding = _rounded(robot, pid, h, settings)
            if rounding and h != raw:
                solvers = _shown_tolerance(robot, pid, Tolerance.symmetric(raw), angle_unit)
                rounding += f", from Solver's {solvers}"
            note = "; ".join(x for x in (note, rounding) if x)
        if current.half_width > 0 and current.lower != -current.upper:
            scale = h / current.half_width
            tol = Tolerance(current.lower * scale, current.upper * scale)
            note = "; ".join(x for x in (note, "asymmetry kept") if x)
        else:
            tol = Tolerance.symmetric(h)
        out[pid] = tol
        if tol != current:
            changes.append(f"{pid}: {_shown_tolerance(robot, pid, current, angle_unit)} -> "
                           f"{_shown_tolerance(robot, pid, tol, angle_unit)}"
                           + (f" ({note})" if note else ""))
    return out, changes


def _rounded(robot: SerialRobot, pid: str, h: float, settings: AllocationSettings) -> tuple[float, str]:
    """``h`` rounded toward tighter onto the project's encoders, ISO grades or link grid."""
    from robotol.core.allocation.iso286 import round_down_to_grade
    from robotol.core.allocation.problem import encoder_resolution

    if is_joint_group(pid):
        if not settings.encoder_counts or robot.joints[parse_parameter_id(pid)[1]].joint_type != "revolute":
            return h, ""
        options = sorted((encoder_resolution(n), n) for n in settings.encoder_counts)
        fitting = [o for o in options if o[0] <= h * (1 + 1e-12)]
        value, counts = fitting[-1] if fitting else options[0]
        return value, f"encoder 2pi/{counts}" + ("" if fitting else ", the finest, looser than Solver's")
    if is_angular(robot, pid):
        return h, ""
    if settings.iso_grades:
        graded = round_down_to_grade(h, robot.nominal(pid))
        if graded is not None:
            return graded[1], f"IT{graded[0]}"
    if settings.link_grid:
        grid = float(settings.link_grid)
        value = math.floor(h / grid * (1 + 1e-12)) * grid
        if value > 0:
            return value, f"grid {grid:g} mm"
    return h, ""


def _shown_tolerance(robot: SerialRobot, pid: str, tol: Tolerance, angle_unit: str = "deg") -> str:
    """``±0.1 mm``, ``-0.05/+0.15 mm``, ``±0.0225°`` or ``±0.000393 rad``."""
    return tolerance_text(tol.lower, tol.upper, is_angular(robot, pid), angle_unit, with_unit=True)
