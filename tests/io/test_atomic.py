"""Atomic replacement: a failed write leaves the old file and no temporary; damaged .vtp files
are reported with their name."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from lamella.io import atomic_path, atomic_write_bytes, atomic_write_text, read_vtp, write_vtp


def test_success_replaces_the_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    with atomic_path(target) as temporary:
        assert temporary.parent == tmp_path
        assert temporary.name.startswith(f".out.txt.tmp-{os.getpid()}-")
        assert not temporary.exists()
        temporary.write_text("new")
        assert target.read_text() == "old"  # not replaced before the block ends
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_exception_keeps_the_old_content_and_removes_the_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"), atomic_path(target) as temporary:
        temporary.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_exception_on_a_new_file_creates_nothing(tmp_path: Path) -> None:
    target = tmp_path / "new.bin"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as temporary:
        temporary.write_bytes(b"x")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_nothing_written_is_an_error(tmp_path: Path) -> None:
    target = tmp_path / "empty.txt"
    with pytest.raises(OSError, match="nothing was written"), atomic_path(target):
        pass
    assert list(tmp_path.iterdir()) == []


def test_missing_directory_is_named(tmp_path: Path) -> None:
    target = tmp_path / "missing" / "out.txt"
    with pytest.raises(FileNotFoundError, match="does not exist"), atomic_path(target):
        pass


def test_suffix_is_appended(tmp_path: Path) -> None:
    with atomic_path(tmp_path / "film.usdc", suffix=".usdc") as temporary:
        assert temporary.suffix == ".usdc"
        temporary.write_bytes(b"")
    assert (tmp_path / "film.usdc").exists()


def test_write_bytes_and_text(tmp_path: Path) -> None:
    atomic_write_bytes(tmp_path / "a.bin", b"\x00\x01")
    assert (tmp_path / "a.bin").read_bytes() == b"\x00\x01"
    atomic_write_text(tmp_path / "b.txt", "µm\nline\r\n")
    assert (tmp_path / "b.txt").read_bytes() == "µm\nline\r\n".encode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin", "b.txt"]


def _written_vtp(tmp_path: Path) -> Path:
    path = tmp_path / "frame.vtp"
    rng = np.random.default_rng(3)
    write_vtp(path, rng.normal(size=(40, 3)), {"h": rng.random(40)}, {"time": 0.5})
    return path


def test_truncated_vtp_names_the_file(tmp_path: Path) -> None:
    path = _written_vtp(tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"frame\.vtp"):
        read_vtp(path)


def test_bad_compressed_data_names_the_file_and_array(tmp_path: Path) -> None:
    path = _written_vtp(tmp_path)
    data = path.read_bytes()
    offset = int(re.search(rb'Name="h" format="appended" offset="(\d+)"', data).group(1))
    start = data.index(b"_", data.index(b"<AppendedData")) + 1 + offset + 4 * 8  # 1 block
    damaged = data[:start] + bytes(b ^ 0x5A for b in data[start:start + 16]) + data[start + 16:]
    path.write_bytes(damaged)
    with pytest.raises(ValueError, match=r"frame\.vtp.*'h'.*compressed"):
        read_vtp(path)


def test_short_array_names_the_file(tmp_path: Path) -> None:
    path = _written_vtp(tmp_path)
    data = path.read_bytes()
    # claim one point more than the arrays hold
    path.write_bytes(data.replace(b'NumberOfPoints="40"', b'NumberOfPoints="41"'))
    with pytest.raises(ValueError, match=r"frame\.vtp"):
        read_vtp(path)


def test_a_write_error_names_the_file_not_its_temporary(tmp_path):
    target = tmp_path / "run.json"
    with pytest.raises(OSError) as info, atomic_path(target) as tmp, open(tmp, "wb"):
        raise OSError(28, "No space left on device")
    assert info.value.errno == 28 and info.value.filename == str(target)
    assert str(target) in str(info.value) and ".tmp-" not in str(info.value)
    assert not list(tmp_path.iterdir())
