"""How fast hostile inputs are refused: every case of issues 25 and before.

Run ``python -m benchmarks.bench_hostile_inputs`` (``--quick`` skips the cases that build
files of hundreds of megabytes). Each case runs in a child process that reports its wall
time and its own peak memory (VmHWM of ``/proc/self/status``; ``ru_maxrss`` would include
the forking parent's size); a case that runs past :data:`TIMEOUT` seconds is killed and
shown as a hang. The budget every case must meet is :data:`BUDGET_MB` and
:data:`BUDGET_SECONDS`; a line over it ends in ``OVER``.

The cases: workbooks (a zip bomb, a billion-joint cell, shared strings inflating to 250 MB,
1,000 parts of 1 MiB), the check's levels, a 55 MB project, a 53 MB URDF of 600,001 links,
a 55 MB recovery copy, and the seven reproductions of issue 25 (URDF limits of ±1e308, a
project with joint ranges of ±1e308 checked in workspace scope, symlink loops as outputs
and in the recovery folder, a URDF FIFO, a recovery copy whose lock is garbage).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

from openpyxl import load_workbook

from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_sample, project_to_dict

#: Peak memory (MB) and seconds every case must stay within.
BUDGET_MB = 300
BUDGET_SECONDS = 10.0
#: Seconds after which a child is killed and its case reported as a hang.
TIMEOUT = 150

CHILD = textwrap.dedent("""
    import io, contextlib, json, sys, time
    start = time.monotonic()
    kind, arg = sys.argv[1], sys.argv[2]
    try:
        if kind == "workbook":
            from robotol.core.io.excel import read_workbook
            read_workbook(arg)
            outcome = "loaded"
        elif kind == "recovery":
            from robotol.app.gui.autosave import scan_recovery_folder
            scan = scan_recovery_folder(arg)
            outcome = f"window can start: {len(scan.files)} offered, {len(scan.set_aside)} set aside"
        else:
            from robotol.app.cli import main
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main(json.loads(arg))
            lines = err.getvalue().strip().splitlines()
            outcome = f"exit {code}" + (f": {lines[-1]}" if lines else "")
    except BaseException as exc:
        from robotol.core.errors import RoboTolError
        raw = "refused" if isinstance(exc, RoboTolError) else f"RAW {type(exc).__name__}"
        outcome = f"{raw}: {exc}"
    # VmHWM: this program's own peak (ru_maxrss would include the forking parent's size)
    peak = next(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith('VmHWM')) / 1024
    print(f"{time.monotonic() - start:.2f} {peak:.0f} {' '.join(outcome.split())[:150]}")
""")


def _run(kind: str, arg: str) -> tuple[float, float, str]:
    try:
        done = subprocess.run([sys.executable, "-c", CHILD, kind, arg], capture_output=True,
                              text=True, timeout=TIMEOUT, env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    except subprocess.TimeoutExpired:
        return float(TIMEOUT), float("nan"), f"HANG: killed after {TIMEOUT} s"
    parts = done.stdout.strip().split(" ", 2)
    if len(parts) < 3:
        return float("nan"), float("nan"), f"child died: {done.stderr.strip()[-150:]}"
    return float(parts[0]), float(parts[1]), parts[2].strip()


def _cli(*args: str) -> tuple[str, str]:
    return "cli", json.dumps(list(args))


# ---- The hostile files


def _shared_strings_workbook(healthy: Path, out: Path, inflated: int = 250 * 10**6) -> None:
    """``healthy`` with a shared-strings part of ``inflated`` bytes that packs about 43 times."""
    strings_type = "application/vnd.openxmlformats-officedocument.spreadsheetml.sharedStrings+xml"
    with zipfile.ZipFile(healthy) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "xl/sharedStrings.xml":
                continue
            if item.filename == "[Content_Types].xml" and b"sharedStrings" not in data:
                data = data.replace(b"</Types>", b'<Override PartName="/xl/sharedStrings.xml" '
                                    b'ContentType="' + strings_type.encode() + b'"/></Types>')
            dst.writestr(item, data)
        with dst.open("xl/sharedStrings.xml", "w", force_zip64=True) as part:
            head = '<?xml version="1.0" encoding="UTF-8"?><sst xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main">'
            part.write(head.encode("ascii"))
            written, k = len(head), 0
            while written < inflated - 200_000:  # blocks of about 100 kB: stay under ``inflated``
                block = "".join(f"<si><t>tolerance of joint {(j * 7919 + k) % 9} link "
                                f"{(j + k) % 97} side {(j * 13 + k) % 5}</t></si>"
                                for j in range(2000))
                part.write(block.encode("ascii"))
                written += len(block)
                k += 1
            part.write(b"</sst>")


def _many_parts_workbook(healthy: Path, out: Path, parts: int = 1000) -> None:
    """``healthy`` with ``parts`` extra parts of 1 MiB each (each under the ratio-exempt size)."""
    with zipfile.ZipFile(healthy) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        filler = b"<x>" + b" " * (2**20 - 7) + b"</x>"
        for k in range(parts):
            dst.writestr(f"xl/media/part{k}.xml", filler)


def _huge_project(out: Path, megabytes: float = 55, recovery: bool = False) -> None:
    """A valid JSON project of about ``megabytes`` MB: robot A with a great many survey poses."""
    doc = project_to_dict(load_sample("robot-a"))
    if recovery:
        doc["recovery"] = {"source": "", "pid": 999_999_999, "saved": "2026-01-01T00:00:00+00:00"}
    pose = "[0.123456789012, -0.523456789012, 0.723456789012, 1.023456789012, 0.323456789012, 0.1]"
    text = json.dumps(doc)
    head, tail = text.split('"poses": [', 1)
    tail = tail.split("]]", 1)[1]
    count = int(megabytes * 10**6) // (len(pose) + 2)
    with open(out, "w", encoding="ascii") as handle:
        handle.write(head + '"poses": [')
        handle.write(", ".join([pose] * 1000))
        for _ in range(count // 1000 - 1):
            handle.write(", " + ", ".join([pose] * 1000))
        handle.write("]" + tail)


def _long_urdf(out: Path, links: int = 600_001) -> None:
    """A URDF chain of ``links`` links (``links - 1`` revolute joints), about 53 MB."""
    with open(out, "w", encoding="ascii") as handle:
        handle.write('<robot name="long">\n<link name="l0"/>\n')
        for k in range(1, links):
            handle.write(f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/>'
                         f'<child link="l{k}"/></joint>\n')
        handle.write("</robot>\n")


def _huge_limits_urdf(out: Path) -> None:
    out.write_text('<robot name="r"><link name="a"/><link name="b"/>'
                   '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>'
                   '<axis xyz="0 0 1"/><limit lower="-1e308" upper="1e308"/></joint></robot>')


def _huge_ranges_project(out: Path) -> None:
    doc = project_to_dict(load_sample("robot-a"))
    for joint in doc["robots"][0]["joints"]:
        joint["qlim"] = [-1e308, 1e308]
    out.write_text(json.dumps(doc))


def main() -> None:
    quick = "--quick" in sys.argv
    folder = Path(tempfile.mkdtemp())
    healthy = folder / "robot-a.xlsx"
    export_workbook(load_sample("robot-a"), healthy, combinations=False, solver=False)
    bomb = folder / "bomb.xlsx"
    with zipfile.ZipFile(healthy) as src, zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        with dst.open("xl/worksheets/zeros.xml", "w", force_zip64=True) as part:
            for _ in range(192):  # 3 GiB of zeros
                part.write(bytes(2**24))
    joints = folder / "joints.xlsx"
    wb = load_workbook(healthy)
    wb["Robot"]["B2"] = 1_000_000_000
    wb.save(joints)
    out_json = str(folder / "out.robotol.json")
    cases: list[tuple[str, tuple[str, str]]] = [
        (f"zip bomb ({bomb.stat().st_size / 1e6:.1f} MB -> 3.2 GB)", ("workbook", str(bomb))),
        ("joint number 1e9", ("workbook", str(joints))),
        ("--levels 1000000000", _cli("check", "sample:robot-a", "--levels", "1000000000")),
        ("--levels 10000000", _cli("check", "sample:robot-a", "--levels", "10000000")),
    ]
    if not quick:
        strings = folder / "strings.xlsx"
        _shared_strings_workbook(healthy, strings)
        parts = folder / "parts.xlsx"
        _many_parts_workbook(healthy, parts)
        project = folder / "huge.robotol.json"
        _huge_project(project)
        urdf = folder / "long.urdf"
        _long_urdf(urdf)
        recovery = folder / "recovery-huge"
        recovery.mkdir()
        _huge_project(recovery / "autosave-1-999999999-1.robotol.json", recovery=True)
        # The largest inputs the limits let through: what a refusal after parsing costs.
        from robotol.core import limits
        from robotol.core.io.excel import importer
        from robotol.core.io.urdf import MAX_URDF_ELEMENTS

        near = folder / "near.robotol.json"  # just under the value count (and the size)
        _huge_project(near, megabytes=limits.MAX_JSON_VALUES * 0.95 * 14.5 / 1e6)
        near_recovery = folder / "recovery-near"
        near_recovery.mkdir()
        _huge_project(near_recovery / "autosave-2-999999999-1.robotol.json",
                      megabytes=limits.MAX_JSON_VALUES * 0.95 * 14.5 / 1e6, recovery=True)
        near_urdf = folder / "near.urdf"
        _long_urdf(near_urdf, links=MAX_URDF_ELEMENTS // 4)
        near_strings = folder / "near-strings.xlsx"
        _shared_strings_workbook(healthy, near_strings, inflated=importer.MAX_SHARED_STRINGS_BYTES)
        cases += [
            (f"at the limit: project {near.stat().st_size / 1e6:.0f} MB", _cli("check", str(near))),
            ("at the limit: recovery copy", ("recovery", str(near_recovery))),
            (f"at the limit: URDF of {MAX_URDF_ELEMENTS // 4 * 3:,} elements",
             _cli("import", str(near_urdf), "-o", out_json)),
            (f"at the limit: shared strings {importer.MAX_SHARED_STRINGS_BYTES // 2**20} MiB",
             ("workbook", str(near_strings))),
        ]
        cases += [
            (f"shared strings 250 MB ({strings.stat().st_size / 1e6:.1f} MB)", ("workbook", str(strings))),
            (f"1,000 parts of 1 MiB ({parts.stat().st_size / 1e6:.1f} MB)", ("workbook", str(parts))),
            (f"project {project.stat().st_size / 1e6:.0f} MB (valid JSON)", _cli("check", str(project))),
            (f"URDF {urdf.stat().st_size / 1e6:.0f} MB, 600,001 links",
             _cli("import", str(urdf), "-o", out_json)),
            ("recovery copy 55 MB (window start scan)", ("recovery", str(recovery))),
        ]
    limits_urdf = folder / "limits.urdf"
    _huge_limits_urdf(limits_urdf)
    ranges = folder / "ranges.robotol.json"
    _huge_ranges_project(ranges)
    loop = folder / "loop.xlsx"
    os.symlink(loop.name, loop)
    loop_json = folder / "loop.robotol.json"
    os.symlink(loop_json.name, loop_json)
    fifo = folder / "fifo.urdf"
    os.mkfifo(fifo)
    loops = folder / "recovery-loop"
    loops.mkdir()
    os.symlink("autosave-x.robotol.json", loops / "autosave-x.robotol.json")
    garbage = folder / "recovery-lock"
    garbage.mkdir()
    (garbage / "autosave-g.robotol.json").write_text(json.dumps(project_to_dict(load_sample("robot-a"))))
    (garbage / "autosave-g.robotol.json.lock").write_bytes(b"\x00garbage\xff\n")
    cases += [
        ("1. URDF limits +-1e308", _cli("import", str(limits_urdf), "-o", out_json)),
        ("2. check --scope workspace, ranges +-1e308", _cli("check", str(ranges), "--scope", "workspace")),
        ("3a. export to a symlink loop", _cli("export", "sample:robot-a", str(loop))),
        ("3b. import -o a symlink loop", _cli("import", str(healthy), "-o", str(loop_json))),
        ("4. symlink loop in the recovery folder", ("recovery", str(loops))),
        ("6. URDF that is a FIFO", _cli("import", str(fifo), "-o", out_json)),
        ("7. recovery copy with a garbage lock", ("recovery", str(garbage))),
    ]
    base_s, base_mb, _ = _run("workbook", str(healthy))
    print(f"baseline: healthy workbook imported in {base_s:.2f} s, peak {base_mb:.0f} MB")
    only = sys.argv[sys.argv.index("--only") + 1].split(",") if "--only" in sys.argv else [""]
    for label, (kind, arg) in cases:
        if not any(word in label for word in only):
            continue
        seconds, mb, outcome = _run(kind, arg)
        over = "" if seconds <= BUDGET_SECONDS and mb <= BUDGET_MB else "  OVER"
        print(f"{label:44s} {seconds:6.2f} s  peak {mb:5.0f} MB  {outcome}{over}", flush=True)


if __name__ == "__main__":
    main()
