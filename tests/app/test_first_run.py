"""First run: the welcome page, the About box and crash-safe autosave with recovery."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import json  # noqa: E402
from dataclasses import replace  # noqa: E402

import pytest  # noqa: E402
from PySide6.QtCore import Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication, QMessageBox  # noqa: E402

from robotol.app.gui.about import about_text  # noqa: E402
from robotol.app.gui.autosave import LOCK_SUFFIX, Autosaver, find_recovery_files, offer_recovery  # noqa: E402
from robotol.app.gui.welcome import WelcomeWidget  # noqa: E402
from robotol.core.io.project import SAMPLES_DIR, load_project, load_sample, save_project  # noqa: E402

# ---- Welcome page


def test_welcome_lists_every_bundled_sample_file(qtbot) -> None:
    widget = WelcomeWidget()
    qtbot.addWidget(widget)
    # Oracle: the files in the samples folder, not core's listing.
    on_disk = sorted(p.name.removesuffix(".robotol.json") for p in SAMPLES_DIR.glob("*.robotol.json"))
    assert widget.sample_specs() == [f"sample:{n}" for n in on_disk]
    titles = [widget.samples_list.item(k).text().splitlines()[0]
              for k in range(widget.samples_list.count())]
    assert titles[on_disk.index("robot-a")] == load_sample("robot-a").name


def test_welcome_double_click_on_a_sample_requests_it_once(qtbot) -> None:
    widget = WelcomeWidget()
    qtbot.addWidget(widget)
    widget.show()
    qtbot.waitExposed(widget)
    row = widget.sample_specs().index("sample:delta")
    lst = widget.samples_list
    lst.scrollToItem(lst.item(row))
    centre = lst.visualItemRect(lst.item(row)).center()
    requested = []
    widget.sig_sample_requested.connect(requested.append)
    # A real double click (QTest's mouseDClick is only its second half): Qt reports it
    # as itemDoubleClicked *and* itemActivated.
    qtbot.mouseClick(lst.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    qtbot.mouseDClick(lst.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    qtbot.wait(50)
    assert requested == ["sample:delta"]  # chosen once, not once per signal
    with pytest.raises(ValueError, match="no bundled sample 'sample:nope'"):
        widget.request_sample("sample:nope")


def test_welcome_keyboard_enter_on_a_sample_requests_it(qtbot) -> None:
    widget = WelcomeWidget()
    qtbot.addWidget(widget)
    widget.show()
    qtbot.waitExposed(widget)
    widget.samples_list.setFocus()
    widget.samples_list.setCurrentRow(widget.sample_specs().index("sample:robot-a"))
    with qtbot.waitSignal(widget.sig_sample_requested) as blocker:
        qtbot.keyClick(widget.samples_list, Qt.Key.Key_Return)
    assert blocker.args == ["sample:robot-a"]


def test_welcome_recent_files_and_new(qtbot, tmp_path) -> None:
    present = tmp_path / "mine.robotol.json"
    save_project(load_sample("robot-a"), present)
    gone = str(tmp_path / "deleted.robotol.json")
    widget = WelcomeWidget(recent=[str(present), gone, str(present)])
    qtbot.addWidget(widget)
    assert widget.recent_paths() == [str(present), gone]  # duplicates dropped, order kept
    assert not widget.recent_list.item(1).flags() & Qt.ItemFlag.ItemIsEnabled
    assert widget.recent_empty.isHidden()
    with qtbot.waitSignal(widget.sig_open_requested) as blocker:
        widget.recent_list.itemActivated.emit(widget.recent_list.item(0))
    assert blocker.args == [str(present)]
    with qtbot.assertNotEmitted(widget.sig_open_requested):
        widget.recent_list.itemActivated.emit(widget.recent_list.item(1))
    with qtbot.waitSignal(widget.sig_new_requested):
        qtbot.mouseClick(widget.new_button, Qt.MouseButton.LeftButton)
    widget.set_recent([])
    assert widget.recent_list.count() == 0
    assert not widget.recent_empty.isHidden()


def test_welcome_open_button_emits_the_chosen_path(qtbot, monkeypatch, tmp_path) -> None:
    from PySide6.QtWidgets import QFileDialog

    chosen = str(tmp_path / "x.robotol.json")
    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: (chosen, "")))
    widget = WelcomeWidget()
    qtbot.addWidget(widget)
    with qtbot.waitSignal(widget.sig_open_requested) as blocker:
        qtbot.mouseClick(widget.open_button, Qt.MouseButton.LeftButton)
    assert blocker.args == [chosen]


# ---- About


def test_about_names_version_licence_and_both_papers() -> None:
    from importlib.metadata import version

    text = about_text()
    assert f"RoboTol {version('robotol')}" in text
    assert "MIT" in text
    assert "Tolerance Calculation for Robot Kinematic Parameters" in text
    assert "Tolerances Design of Parallel Link Robots" in text


# ---- Autosave and recovery


def _dirty_project():
    project = load_sample("robot-a")
    return replace(project, name="edited robot A")


def test_autosave_writes_a_readable_copy_and_removes_it_when_clean(qtbot, tmp_path) -> None:
    state = {"project": _dirty_project()}
    saver = Autosaver(lambda: state["project"], interval=0.05, folder=tmp_path / "recovery",
                      source="sample:robot-a")
    saver.start()
    with qtbot.waitSignal(saver.sig_autosaved, timeout=3000) as blocker:
        pass
    path = blocker.args[0]
    assert path == str(saver.path)
    assert load_project(path) == state["project"]  # the copy is the project, exactly
    assert json.loads(saver.path.read_text())["recovery"]["source"] == "sample:robot-a"
    state["project"] = None  # saved: nothing to recover
    qtbot.waitUntil(lambda: not saver.path.exists(), timeout=3000)
    saver.stop()
    assert not saver.is_active()


def test_autosave_write_is_atomic(tmp_path, monkeypatch) -> None:
    import robotol.core.io.project as project_io

    folder = tmp_path / "recovery"
    saver = Autosaver(_dirty_project, interval=60, folder=folder)
    assert saver.save_now() == saver.path
    before = saver.path.read_bytes()

    def failing_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(project_io.os, "fsync", failing_fsync)
    saver.set_source("elsewhere")
    failures = []
    saver.sig_autosave_failed.connect(failures.append)
    assert saver.save_now() is None
    assert saver.path.read_bytes() == before  # the earlier copy is intact
    # No temporary file left: only the copy and this window's lock.
    assert sorted(p.name for p in folder.iterdir()) == [saver.path.name, saver.path.name + LOCK_SUFFIX]
    assert "disk full" in failures[0]


def test_stop_removes_the_copy_and_a_crash_leaves_it_for_recovery(tmp_path) -> None:
    folder = tmp_path / "recovery"
    closed = Autosaver(_dirty_project, folder=folder)
    closed.save_now()
    closed.stop()  # normal close
    assert find_recovery_files(folder) == []
    crashed = Autosaver(_dirty_project, folder=folder, source="/work/a.robotol.json")
    crashed.save_now()
    _crash(crashed)
    (folder / "junk.robotol.json").write_text("{not json")
    files = find_recovery_files(folder)
    assert [f.path for f in files] == [crashed.path]
    assert files[0].project_name == "edited robot A"
    assert files[0].source == "/work/a.robotol.json"
    assert files[0].load() == _dirty_project()
    assert find_recovery_files(folder, exclude=[crashed.path]) == []
    assert find_recovery_files(tmp_path / "missing") == []


def _crash(saver: Autosaver) -> None:
    """The process dies here: the OS drops its lock, and its copy is a crash's to recover."""
    saver._lock.unlock()


def _click_later(text: str) -> None:
    def click() -> None:
        box = QApplication.activeModalWidget()
        assert isinstance(box, QMessageBox)
        for button in box.buttons():
            if button.text().replace("&", "") == text:
                button.click()
                return
        raise AssertionError(f"no button {text!r}")

    QTimer.singleShot(0, click)


@pytest.mark.parametrize(("button", "restored", "kept"),
                         [("Restore", 1, True), ("Discard", 0, False), ("Later", 0, True)])
def test_offer_recovery_buttons(qtbot, tmp_path, button, restored, kept) -> None:
    folder = tmp_path / "recovery"
    saver = Autosaver(_dirty_project, folder=folder)
    saver.save_now()
    _crash(saver)
    files = find_recovery_files(folder)
    _click_later(button)
    chosen = offer_recovery(None, files)
    assert len(chosen) == restored
    assert saver.path.exists() is kept
    assert offer_recovery(None, []) == []
