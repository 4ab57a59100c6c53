"""Kill a saving child at random moments: the target is always the old or the new file.

A child process saves two different projects, alternately, to one target as fast as it can.
The test signals it at random moments (SIGTERM and SIGKILL) and then checks that the target
loads as one of the two projects, and that no temporary file is left: at once after SIGTERM
(the signal handler removes it), after the next save into the folder after SIGKILL (the sweep).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from robotol.core.io.atomic_file import TEMP_MARK
from robotol.core.io.project import load_project, save_project

ROUNDS_PER_SIGNAL = 5  # the observer tests (test_atomic_writer_mutations.py) catch a non-atomic writer

CHILD = textwrap.dedent("""
    import sys
    from dataclasses import replace
    from robotol.core.io.atomic_file import install_signal_cleanup
    from robotol.core.io.project import load_project, save_project

    install_signal_cleanup()
    base = load_project("sample:robot-a")
    # Many survey poses make each save take a while, so a signal often lands mid-write (2,000:
    # about 190 kB a save, several saves, each with its fsyncs and rename, in the 0.4 s window).
    study = base.main
    poses = tuple(tuple(0.001 * (k + j) for j in range(study.robot.dof)) for k in range(2_000))
    many = (replace(study, poses=poses),)
    first = replace(base, name="first", studies=many)
    second = replace(base, name="second", studies=many)
    target = sys.argv[1]
    save_project(first, target)
    print("ready", flush=True)
    while True:
        save_project(second, target)
        save_project(first, target)
""")


def _temporaries(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if TEMP_MARK in p.name)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_killed_save_leaves_the_old_or_the_new_file(tmp_path, signum):
    rng = random.Random(signum)
    target = tmp_path / "p.robotol.json"
    names = set()
    for _ in range(ROUNDS_PER_SIGNAL):
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(target)],
                                 stdout=subprocess.PIPE, text=True)
        try:
            assert child.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.0, 0.4))
            os.kill(child.pid, signum)
            child.wait(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
            child.stdout.close()
        project = load_project(target)  # whole: the old or the new
        assert project.name in ("first", "second")
        names.add(project.name)
        if signum == signal.SIGTERM:
            assert _temporaries(tmp_path) == []
        else:
            save_project(project, tmp_path / "other.robotol.json")  # the next save sweeps
            assert _temporaries(tmp_path) == []
    assert child.returncode == -signum


EXPORT_CHILD = textwrap.dedent("""
    import sys
    from dataclasses import replace
    from robotol.core.serial.check import check_study
    from robotol.core.io.atomic_file import install_signal_cleanup
    from robotol.core.io.excel import export_workbook
    from robotol.core.io.project import load_project

    install_signal_cleanup()
    first = load_project("sample:robot-a")
    second = replace(first, name="second")
    check = check_study(first.main, levels=2)
    target = sys.argv[1]
    export_workbook(first, target, check=check, combinations=False)
    print("ready", flush=True)
    while True:  # combinations make each export take a while and use openpyxl's sheet buffers
        for project in (second, first):
            export_workbook(project, target, check=check, combination_levels=3,
                            max_combination_rows=40_000)
""")
EXPORT_ROUNDS_PER_SIGNAL = 3


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_killed_export_leaves_the_old_or_the_new_workbook(tmp_path, signum):
    from robotol.core.io.excel import read_workbook

    rng = random.Random(100 + signum)
    target = tmp_path / "book.xlsx"
    system_temp = tmp_path / "system-temp"  # the child's TMPDIR, where openpyxl would put buffers
    system_temp.mkdir()
    env = {**os.environ, "TMPDIR": str(system_temp)}
    for _ in range(EXPORT_ROUNDS_PER_SIGNAL):
        child = subprocess.Popen([sys.executable, "-c", EXPORT_CHILD, str(target)],
                                 stdout=subprocess.PIPE, text=True, env=env)
        try:
            assert child.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.2, 2.0))
            os.kill(child.pid, signum)
            child.wait(timeout=60)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
            child.stdout.close()
        assert read_workbook(target).name in ("Robot A (serial paper Tables 1-2)", "second")
        if signum == signal.SIGKILL:
            save_project(load_project("sample:robot-a"), tmp_path / "sweep.robotol.json")
        assert _temporaries(tmp_path) == []
    assert os.listdir(system_temp) == []  # openpyxl's sheet buffers live beside the target
