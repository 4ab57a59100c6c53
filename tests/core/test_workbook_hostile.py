"""Workbooks as untrusted input: bombs, lies, huge numbers, special files and fuzzed XML.

Each hostile workbook is made here, in the test (nothing large is committed); each must be
refused with a WorkbookError naming the file (and the cell where there is one), quickly and
in bounded memory, or load completely.
"""

from __future__ import annotations

import io
import os
import struct
import subprocess
import sys
import textwrap
import zipfile
import zlib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from openpyxl import load_workbook

from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import load_sample


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    """Robot A's workbook without results: the healthy starting point of every mutation."""
    path = tmp_path_factory.mktemp("books") / "robot-a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False)
    return path


def _edited(book: Path, target: Path, sheet: str, cell: str, value) -> Path:
    wb = load_workbook(book)
    wb[sheet][cell] = value
    wb.save(target)
    return target


def _header_cell(book: Path, sheet: str, label: str) -> str:
    wb = load_workbook(book, read_only=True)
    for row in wb[sheet].iter_rows(max_row=20):
        for cell in row:
            if isinstance(cell.value, str) and cell.value.split(" [")[0].strip().lower() == label:
                wb.close()
                return cell.coordinate
    raise AssertionError(f"no {label!r} header on {sheet}")


def test_healthy_book_loads(book):
    assert read_workbook(book).main.robot == load_sample("robot-a").main.robot


BOMB = textwrap.dedent("""
    import resource, sys, time, zipfile
    from robotol.core.io.excel import WorkbookError, read_workbook
    start = time.monotonic()
    try:
        read_workbook(sys.argv[1])
    except WorkbookError as exc:
        message = str(exc)
    # VmHWM: this program's own peak (ru_maxrss would include the forking parent's size)
    peak = next(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith('VmHWM')) / 1024
    print(f"{time.monotonic() - start:.2f} {peak:.0f} {message}")
""")


def _refused_in_a_child(path: Path) -> tuple[float, float, str]:
    out = subprocess.run([sys.executable, "-c", BOMB, str(path)], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split(" ", 2)
    return float(out[0]), float(out[1]), out[2].strip()


#: The bomb's part: 72 blocks of 16 MiB of zeros (1.2 GB).
BOMB_BLOCK, BOMB_BLOCKS = 2**24, 72


def _deflated_zeros(block: int, blocks: int) -> bytes:
    """A raw deflate stream of ``block * blocks`` zero bytes, made by deflating one block.

    A full flush resets the compressor, so every block packs to the same bytes: repeating them
    gives the stream zipfile would write, in a fraction of a second instead of deflating 1.2 GB.
    """
    packer = zlib.compressobj(9, zlib.DEFLATED, -15)
    one = packer.compress(bytes(block)) + packer.flush(zlib.Z_FULL_FLUSH)
    return one * blocks + packer.flush(zlib.Z_FINISH)


def _zip_with_deflated_part(parts: dict[str, bytes], name: str, deflated: bytes, size: int,
                            crc: int, target: Path) -> None:
    """A zip of ``parts`` (deflated here) and one more part given as its raw deflate stream, with
    its true size and CRC-32: the local headers, central directory and end record written by hand."""
    members = [(n, zlib.compress(data, 9)[2:-4], len(data), zlib.crc32(data)) for n, data in parts.items()]
    members.append((name, deflated, size, crc))
    local, central = bytearray(), bytearray()
    for member, packed, unpacked, checksum in members:
        encoded = member.encode()
        fields = (8, 0, 0x21, checksum, len(packed), unpacked, len(encoded))  # deflate, 1980-01-01
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, *fields, 0, 0, 0, 0, 0,
                               len(local)) + encoded
        local += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, *fields, 0) + encoded + packed
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members), len(members), len(central),
                      len(local), 0)
    target.write_bytes(bytes(local + central + end))


def test_a_zip_bomb_is_refused_in_seconds_and_little_memory(book, tmp_path):
    """A part of 1.2 GB of zeros packs to about 1.2 MB: refused from its declared size."""
    bomb = tmp_path / "bomb.xlsx"
    crc = 0
    for _ in range(BOMB_BLOCKS):
        crc = zlib.crc32(bytes(BOMB_BLOCK), crc)
    _zip_with_deflated_part(_parts(book), "xl/worksheets/zeros.xml",
                            _deflated_zeros(BOMB_BLOCK, BOMB_BLOCKS), BOMB_BLOCK * BOMB_BLOCKS, crc, bomb)
    assert bomb.stat().st_size < 3 * 2**20
    # A true bomb: zipfile reads it, the healthy parts whole, and the zeros part declares 1.2 GB
    # and inflates to zeros across its repeated blocks (the first two read here, not all 1.2 GB).
    with zipfile.ZipFile(bomb) as package:
        assert {n: package.read(n) for n in _parts(book)} == _parts(book)
        assert package.getinfo("xl/worksheets/zeros.xml").file_size == BOMB_BLOCK * BOMB_BLOCKS
        with package.open("xl/worksheets/zeros.xml") as part:
            assert part.read(2 * BOMB_BLOCK) == bytes(2 * BOMB_BLOCK)
    _, peak_mb, message = _refused_in_a_child(bomb)  # time: benchmarks/bench_hostile_inputs.py
    assert "unpacks to" in message  # refused from the declared sizes, before any part is inflated
    assert "zip bomb" in message
    assert str(bomb) in message
    assert peak_mb < 300


def test_a_part_that_lies_about_its_size_is_refused(book, tmp_path):
    """The central directory says 1 KB, the part inflates to 40 MB."""
    liar = tmp_path / "liar.xlsx"
    with zipfile.ZipFile(book) as src, zipfile.ZipFile(liar, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item.filename))
        dst.writestr("xl/media/big.bin", bytes(40 * 2**20))
    data = bytearray(liar.read_bytes())
    for signature, size_offset in ((b"PK\x01\x02", 24), (b"PK\x03\x04", 22)):
        name = b"xl/media/big.bin"
        at = 0
        while (at := data.find(signature, at)) >= 0:
            name_offset = at + (46 if signature == b"PK\x01\x02" else 30)
            if data[name_offset:name_offset + len(name)] == name:
                data[at + size_offset:at + size_offset + 4] = struct.pack("<I", 1024)
            at += 4
    liar.write_bytes(bytes(data))
    with pytest.raises(WorkbookError, match=r"liar\.xlsx: .*(larger than it declares|damaged)"):
        read_workbook(liar)


def test_a_billion_joint_number_is_refused_at_once(book, tmp_path):
    column = _header_cell(book, "Robot", "joint")
    cell = f"{column[0]}{int(column[1:]) + 1}"
    path = _edited(book, tmp_path / "joints.xlsx", "Robot", cell, 1_000_000_000)
    with pytest.raises(WorkbookError, match=rf"Robot!{cell}: joint number must be from 1 to 64"):
        read_workbook(path)


def test_huge_levels_in_settings_are_refused(book, tmp_path):
    wb = load_workbook(book)
    ws = wb["Settings"]
    row = next(r for r in ws.iter_rows() if r[0].value == "check levels")
    row[1].value = 10**9
    wb.save(tmp_path / "levels.xlsx")
    with pytest.raises(WorkbookError, match="check levels must be between 2 and 1,000"):
        read_workbook(tmp_path / "levels.xlsx")


def test_a_repeated_header_is_an_error_naming_both_cells(book, tmp_path):
    first = _header_cell(book, "Poses", "q1")
    wb = load_workbook(book)
    ws = wb["Poses"]
    spare = ws.cell(row=int(first[1:]), column=ws.max_column + 1)
    spare.value = ws[first].value
    wb.save(tmp_path / "twice.xlsx")
    with pytest.raises(WorkbookError, match=rf"Poses!{spare.coordinate}: column 'q1' appears twice "
                                            rf"\(also Poses!{first}\)"):
        read_workbook(tmp_path / "twice.xlsx")


def test_special_truncated_and_old_files_get_their_own_message(book, tmp_path):
    fifo = tmp_path / "pipe.xlsx"
    os.mkfifo(fifo)
    with pytest.raises(WorkbookError, match="pipe.xlsx: not a regular file"):
        read_workbook(fifo)
    truncated = tmp_path / "cut.xlsx"
    truncated.write_bytes(book.read_bytes()[: book.stat().st_size // 2])
    with pytest.raises(WorkbookError, match=r"cut\.xlsx: damaged or truncated"):
        read_workbook(truncated)
    old = tmp_path / "old.xlsx"
    old.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(600))
    with pytest.raises(WorkbookError, match=r"old\.xlsx: an old Excel \.xls"):
        read_workbook(old)


def test_too_many_rows_are_refused_with_the_sheet(book, tmp_path, monkeypatch):
    from robotol.core.io.excel import reader as excel_reader

    monkeypatch.setattr(excel_reader, "MAX_SHEET_ROWS", 5)
    with pytest.raises(WorkbookError, match=r"robot-a\.xlsx: [_\w ]+: more than 5 rows"):
        read_workbook(book)


def test_the_import_is_time_bound_and_cancellable(book):
    from robotol.core.progress import Cancelled

    with pytest.raises(WorkbookError, match="reading took longer than 0 s"):
        read_workbook(book, time_limit=0.0)
    with pytest.raises(Cancelled):
        read_workbook(book, progress=lambda done, total: False)


def _parts(book: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(book) as package:
        return {item.filename: package.read(item.filename) for item in package.infolist()}


#: Exception texts of openpyxl that used to reach the user as "damaged workbook: ...".
RAW_OPENPYXL_WORDS = ("IndexError", "list index out of range", "invalid literal for int()",
                      "expected <class", "KeyError")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_workbook_xml_loads_or_raises_the_domain_error(book, tmp_path, data):
    parts = _parts(book)
    name = data.draw(st.sampled_from(sorted(n for n in parts if n.endswith(".xml"))))
    xml = bytearray(parts[name])
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, max(len(xml) - 1, 0)))
        kind = data.draw(st.sampled_from(["flip", "cut", "insert", "swap-tag"]))
        if kind == "flip" and xml:
            xml[at] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del xml[at:at + data.draw(st.integers(1, 200))]
        elif kind == "insert":
            xml[at:at] = data.draw(st.sampled_from(
                [b"<row r=\"999999999\">", b"<c r=\"A1\" t=\"s\"><v>99999</v></c>", b"&#0;", b"]]>",
                b"<!DOCTYPE x [<!ENTITY a \"aaaa\">]>", b"<v>1e400</v>", b"<v>nan</v>", b"\xff\xfe"]))
        else:
            xml = bytearray(bytes(xml).replace(b"<row", b"<col", 1))
    parts[name] = bytes(xml)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as package:
        for part, content in parts.items():
            package.writestr(part, content)
    path = tmp_path / "mutant.xlsx"
    path.write_bytes(buffer.getvalue())
    try:
        read_workbook(path, time_limit=20.0)
    except WorkbookError as exc:
        refusal = str(exc)
    else:
        refusal = str(path)
    assert refusal.startswith(str(path))
    # openpyxl's own words never reach the user (issue 25): the part or sheet, in plain words
    assert not any(raw in refusal for raw in RAW_OPENPYXL_WORDS), refusal
    if "damaged workbook" in refusal or "cannot open the workbook" in refusal:
        assert name in refusal or "(part " in refusal, refusal
