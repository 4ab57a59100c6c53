"""The main window's actions, menus and toolbar, as tables.

:data:`ACTIONS` lists every action: its name (the window's attribute is
``action_<name>``), text, shortcut, tip, icon and the window method it calls.
:data:`MENUS` and :data:`TOOLBAR` lay the actions out by name; ``"-"`` is a
separator, a :class:`Submenu` an empty submenu the window fills, and an
``"@name"`` toolbar entry a place where the window puts its own widgets.
Undo and Redo are the undo stack's own actions (their text follows the edit).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QAction, QActionGroup, QKeySequence, QUndoStack
from PySide6.QtWidgets import QMainWindow, QMenu, QMenuBar, QStyle, QToolBar

_std = QKeySequence.StandardKey
_pix = QStyle.StandardPixmap

#: Shortcut of Run → Verify workspace (F10 opens the menu bar on Windows and some Linux desktops).
WORKSPACE_SHORTCUT = "Ctrl+Shift+W"
SEPARATOR = "-"
#: Undo and Redo keys on every platform: Excel's Ctrl+Y and the desktop's Ctrl+Shift+Z both redo.
UNDO_KEYS = ("Ctrl+Z",)
REDO_KEYS = ("Ctrl+Y", "Ctrl+Shift+Z")


@dataclass(frozen=True)
class ActionSpec:
    """One action of the window.

    ``slot`` names the window method the action calls: with ``args`` on
    ``triggered``, or with the checked state on ``toggled``.
    """

    name: str
    text: str
    slot: str
    args: tuple[Any, ...] = ()
    shortcut: str | QKeySequence.StandardKey | None = None
    tip: str = ""
    icon: QStyle.StandardPixmap | None = None
    signal: Literal["triggered", "toggled"] = "triggered"
    checkable: bool = False
    group: str = ""
    """Checkable actions of one group exclude each other."""
    context: Qt.ShortcutContext | None = None
    enabled: bool = True


@dataclass(frozen=True)
class Submenu:
    """A submenu the window fills (the recent files, the samples)."""

    key: str
    title: str


ACTIONS: tuple[ActionSpec, ...] = (
    # File
    ActionSpec("new", "&New", "new_project", shortcut=_std.New, tip="New project", icon=_pix.SP_FileIcon),
    ActionSpec("open", "&Open…", "open_dialog", shortcut=_std.Open, tip="Open a project or workbook",
               icon=_pix.SP_DialogOpenButton),
    ActionSpec("import", "&Import Excel workbook…", "import_excel", (None,),
               tip="Read a project from an .xlsx workbook"),
    ActionSpec("import_urdf", "Import &URDF…", "import_urdf", (None,),
               tip="Read a robot's chain from a URDF file into a new project"),
    ActionSpec("save", "&Save", "save", shortcut=_std.Save, tip="Save the project",
               icon=_pix.SP_DialogSaveButton),
    ActionSpec("save_as", "Save &As…", "save_as", (None,), shortcut=_std.SaveAs,
               tip="Save the project to another file"),
    ActionSpec("export_excel", "&Export to Excel…", "export_excel", (None,), shortcut="Ctrl+E",
               tip="Write the project and its results to an .xlsx workbook"),
    ActionSpec("export_report", "Export design re&port…", "export_report", (None,),
               tip="Write the design report as HTML or PDF"),
    ActionSpec("quit", "&Quit", "close", shortcut=_std.Quit, tip="Close the window"),
    # Edit: the sheets handle the Copy/Paste keys themselves; the menu shows the standard keys.
    ActionSpec("copy", "&Copy", "copy_cells", shortcut=_std.Copy, tip="Copy the selected cells",
               context=Qt.ShortcutContext.WidgetShortcut),
    ActionSpec("paste", "&Paste", "paste_cells", shortcut=_std.Paste, tip="Paste cells from a spreadsheet",
               context=Qt.ShortcutContext.WidgetShortcut),
    ActionSpec("insert_rows", "&Insert rows", "insert_rows", shortcut="Ctrl+Shift+=",
               tip="Insert rows above the selection"),
    ActionSpec("delete_rows", "&Delete rows", "delete_rows", shortcut="Ctrl+-",
               tip="Delete the selected rows"),
    # Run
    ActionSpec("check", "&Check", "run_check", shortcut="F5",
               tip="Exact check of every tolerance combination", icon=_pix.SP_MediaPlay),
    ActionSpec("allocate", "&Allocate", "run_allocate", shortcut="F6",
               tip="First allocation of link and joint tolerances"),
    ActionSpec("autofix", "Auto-&fix", "run_autofix", shortcut="F7",
               tip="Narrow the tolerances until the check passes, then loosen"),
    ActionSpec("autofix_options", "Auto-fix &options…", "edit_autofix_options",
               tip="Narrow only, or narrow then loosen up to a chosen margin of r"),
    ActionSpec("transfer", "&Transfer to family", "run_transfer", shortcut="F8",
               tip="Transfer the sample's tolerances to the other robots"),
    ActionSpec("delta", "&Delta design", "run_delta_design", shortcut="F9",
               tip="Cost-minimal tolerances of the delta robot"),
    ActionSpec("workspace", "Verify &workspace", "run_workspace", shortcut=WORKSPACE_SHORTCUT,
               tip="Search the joint ranges for the worst pose and check it exactly"),
    ActionSpec("monte_carlo", "&Monte Carlo check…", "run_monte_carlo",
               tip="Sample the tolerances at every survey pose: % outside r with its 95 % interval "
                   "(answers where the exact check is over its budget)"),
    ActionSpec("yield", "Allocate for a &yield target…", "run_yield_allocation",
               tip="Cheapest tolerances of which a fraction Y of robots meets r at every pose "
                   "(independent deviations; verified by Monte Carlo through exact kinematics)"),
    ActionSpec("apply", "Apply allocated tolerances", "apply_last_tolerances",
               tip="Put the last allocation or auto-fix into the project"),
    ActionSpec("cancel", "Cancel", "cancel_job", shortcut=_std.Cancel, tip="Stop the running job",
               icon=_pix.SP_BrowserStop, context=Qt.ShortcutContext.WindowShortcut, enabled=False),
    # View
    ActionSpec("degrees", "Angles in &degrees", "set_angle_unit", ("deg",), checkable=True, group="angle"),
    ActionSpec("radians", "Angles in &radians", "set_angle_unit", ("rad",), checkable=True, group="angle"),
    ActionSpec("split", "&Lower/upper tolerance columns", "set_split_tolerances", signal="toggled",
               checkable=True),
    ActionSpec("dark", "Dar&k palette", "set_dark_palette", signal="toggled", checkable=True),
    # Help
    ActionSpec("welcome", "&Welcome", "show_welcome",
               tip="Show the start page: samples, recent projects, New and Open"),
    ActionSpec("user_guide", "&User guide", "show_user_guide", shortcut="F1",
               tip="The user guide: the sheets, the checks, allocation, transfer, Excel"),
    ActionSpec("shortcuts", "&Keyboard shortcuts", "show_shortcuts", shortcut="Ctrl+F1",
               tip="List the keyboard shortcuts of the window and the sheets"),
    ActionSpec("about", "&About RoboTol", "show_about"),
    # Robot (robotol.app.gui.robot_conversion)
    ActionSpec("convert_dh", "Convert to &D-H table…", "convert_to_dh",
               tip="Replace the chain (URDF) robot by its D-H table (Hayati's beta where axes are "
                   "parallel), with default tolerances; one undo step", enabled=False),
    ActionSpec("convert_chain", "Convert to &chain form", "convert_to_chain",
               tip="Replace the D-H robot by its chain (URDF-style) form, exactly, keeping every "
                   "tolerance; one undo step", enabled=False),
)

MENUS: tuple[tuple[str, tuple[str | Submenu, ...]], ...] = (
    ("&File", ("welcome", "new", "open", Submenu("recent", "Open &Recent"), Submenu("samples", "&Samples"),
               "import", "import_urdf", "export_excel", "export_report", SEPARATOR, "save", "save_as",
               SEPARATOR, "quit")),
    ("&Edit", ("undo", "redo", SEPARATOR, "copy", "paste", SEPARATOR, "insert_rows", "delete_rows",
               SEPARATOR, Submenu("add_robots", "Add family &robots from"))),
    ("R&obot", ("convert_dh", "convert_chain")),
    ("&View", ("degrees", "radians", SEPARATOR, "split", "dark")),
    ("&Run", ("check", "monte_carlo", "workspace", "allocate", "yield", "autofix", "autofix_options",
              "transfer", "delta", SEPARATOR, "apply", "cancel")),
    ("&Help", ("welcome", "user_guide", "shortcuts", SEPARATOR, "about")),
)

TOOLBAR: tuple[str, ...] = (
    "new", "open", "save", SEPARATOR, "undo", "redo", SEPARATOR, "@robot", SEPARATOR,
    "check", "workspace", "allocate", "autofix", "transfer", "delta",
)
#: Shorter toolbar texts (the menus keep the full ones): the toolbar fits a 1024-pixel window.
TOOLBAR_TEXTS: dict[str, str] = {"workspace": "Workspace", "transfer": "Transfer", "delta": "Delta"}


def build_actions(window: QMainWindow, undo_stack: QUndoStack,
                  specs: tuple[ActionSpec, ...] = ACTIONS) -> dict[str, QAction]:
    """Every action of ``specs`` (plus ``"undo"`` and ``"redo"``), added to ``window``, by name."""
    icon = window.style().standardIcon
    actions: dict[str, QAction] = {}
    groups: dict[str, QActionGroup] = {}
    for spec in specs:
        act = QAction(spec.text, window)
        act.setObjectName(f"action_{spec.name}")
        if spec.shortcut is not None:
            act.setShortcut(QKeySequence(spec.shortcut))
        if spec.tip:
            act.setStatusTip(spec.tip)
            act.setToolTip(spec.tip)
        if spec.icon is not None:
            act.setIcon(icon(spec.icon))
        if spec.context is not None:
            act.setShortcutContext(spec.context)
        act.setCheckable(spec.checkable)
        if spec.group:
            groups.setdefault(spec.group, QActionGroup(window)).addAction(act)
        slot = getattr(window, spec.slot)
        if spec.signal == "toggled":
            act.toggled.connect(slot)
        else:
            act.triggered.connect(_call(slot, spec.args))
        act.setEnabled(spec.enabled)
        window.addAction(act)
        actions[spec.name] = act

    for name, make, keys, pixmap in (("undo", undo_stack.createUndoAction, UNDO_KEYS, _pix.SP_ArrowBack),
                                     ("redo", undo_stack.createRedoAction, REDO_KEYS, _pix.SP_ArrowForward)):
        act = make(window, f"&{name.title()}")
        act.setObjectName(f"action_{name}")
        act.setShortcuts([QKeySequence(key) for key in keys])
        act.setIcon(icon(pixmap))
        act.setIconText(name.title())
        window.addAction(act)
        actions[name] = act
    return actions


def build_menus(bar: QMenuBar, actions: Mapping[str, QAction],
                layout: tuple[tuple[str, tuple[str | Submenu, ...]], ...] = MENUS) -> dict[str, QMenu]:
    """The menus of ``layout`` on ``bar``; returns the (empty) submenus by key."""
    submenus: dict[str, QMenu] = {}
    for title, entries in layout:
        menu = bar.addMenu(title)
        for entry in entries:
            if isinstance(entry, Submenu):
                submenus[entry.key] = menu.addMenu(entry.title)
            elif entry == SEPARATOR:
                menu.addSeparator()
            else:
                menu.addAction(actions[entry])
    return submenus


def build_toolbar(window: QMainWindow, actions: Mapping[str, QAction],
                  widgets: Mapping[str, Callable[[QToolBar], None]],
                  layout: tuple[str, ...] = TOOLBAR) -> QToolBar:
    """The main toolbar of ``layout``; ``widgets[name](toolbar)`` adds the ``"@name"`` entries."""
    toolbar = QToolBar("Main", window)
    toolbar.setObjectName("main_toolbar")
    toolbar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
    toolbar.setIconSize(QSize(16, 16))
    for entry in layout:
        if entry == SEPARATOR:
            toolbar.addSeparator()
        elif entry.startswith("@"):
            widgets[entry[1:]](toolbar)
        else:
            action = actions[entry]
            if entry in TOOLBAR_TEXTS:
                action.setIconText(TOOLBAR_TEXTS[entry])
            toolbar.addAction(action)
    window.addToolBar(toolbar)
    return toolbar


def _call(slot: Callable[..., object], args: tuple[Any, ...]) -> Callable[..., None]:
    """A ``triggered`` handler calling ``slot(*args)`` (the checked flag dropped)."""

    def handler(checked: bool = False) -> None:
        slot(*args)

    return handler
