"""Fuzz every reader (hypothesis): arbitrary bytes and mutated valid files give the reader's own
BadInput or a valid result, never another exception, within a time and memory bound.

Readers: TRC, BVH, C3D (Intel, DEC, MIPS), the colour-table file, the inverse-model file and
the perception-log reader (opening, the scan, and decoding every message). `make test` runs
`FAST_EXAMPLES` per reader and input kind; the slow variant (`make test-all`) runs
`SLOW_EXAMPLES`. A mutation is up to 8 single-byte edits at any position, plus an optional
cut of the file's end.
"""

from __future__ import annotations

import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import bad_files as B
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.inverse import nets_file
from robotlib.log import LogReader
from robotlib.motion import read_bvh, read_c3d, read_trc
from vision import table_file

FAST_EXAMPLES = 30
SLOW_EXAMPLES = 500
MAX_SECONDS = 5.0  # per example
MAX_PEAK_BYTES = 64 * 1024 * 1024  # per example (traced Python and numpy allocations)


def _read_log(path: Path) -> None:
    with LogReader(path) as r:
        _ = r.info.recovery
        for _ in r.messages():
            pass


READERS: dict[str, tuple[str, Callable[[Path], object]]] = {
    "trc": (".trc", read_trc),
    "bvh": (".bvh", read_bvh),
    "c3d-intel": (".c3d", read_c3d),
    "c3d-dec": (".c3d", read_c3d),
    "c3d-mips": (".c3d", read_c3d),
    "colour-table": (".npz", table_file.load),
    "inverse-model": (".npz", nets_file.load),
    "log": (".mcap", _read_log),
}


def _valid(name: str, tmp: Path) -> bytes:
    if name == "trc":
        return B.trc(rows=12)
    if name == "bvh":
        return B.bvh()
    if name.startswith("c3d"):
        return B.c3d(tmp, name.split("-")[1])
    if name == "colour-table":
        return B.COLOUR_TABLE.read_bytes()
    if name == "inverse-model":
        return B.INVERSE.read_bytes()
    return B.log_with_message(b'{"state": "x"}')


_SAMPLES: dict[str, bytes] = {}


def _sample(name: str) -> bytes:
    if name not in _SAMPLES:
        with tempfile.TemporaryDirectory() as tmp:
            _SAMPLES[name] = _valid(name, Path(tmp))
    return _SAMPLES[name]


def _run(name: str, data: bytes) -> str:
    """Read ``data`` with the reader: "ok" or "bad input"; anything else fails the test."""
    suffix, reader = READERS[name]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"f{suffix}"
        path.write_bytes(data)
        tracemalloc.start()
        t0 = time.perf_counter()
        try:
            reader(path)
            outcome = "ok"
        except BadInput as exc:
            assert "\n" not in str(exc)
            outcome = "bad input"
        finally:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        elapsed = time.perf_counter() - t0
    assert elapsed < MAX_SECONDS, f"{name}: {elapsed:.1f} s"
    assert peak < MAX_PEAK_BYTES, f"{name}: {peak} bytes"
    return outcome


_edits = st.lists(st.tuples(st.integers(0, 2**31), st.integers(0, 255)), min_size=1,
                  max_size=8)
_cut = st.one_of(st.none(), st.integers(0, 2**31))


def _mutate(data: bytes, edits: list[tuple[int, int]], cut: int | None) -> bytes:
    bad = bytearray(data)
    for pos, value in edits:
        bad[pos % len(bad)] = value
    return bytes(bad if cut is None else bad[:cut % (len(bad) + 1)])


def _fuzz_bytes(name: str, n: int) -> None:
    @settings(max_examples=n, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(data=st.binary(max_size=4096))
    def run(data: bytes) -> None:
        _run(name, data)

    run()


def _fuzz_mutations(name: str, n: int) -> None:
    sample = _sample(name)
    outcomes: list[str] = []

    @settings(max_examples=n, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(edits=_edits, cut=_cut)
    def run(edits: list[tuple[int, int]], cut: int | None) -> None:
        outcomes.append(_run(name, _mutate(sample, edits, cut)))

    run()
    assert outcomes


@pytest.mark.parametrize("name", sorted(READERS))
def test_valid_samples_are_read(name) -> None:
    assert _run(name, _sample(name)) == "ok"


@pytest.mark.parametrize("name", sorted(READERS))
def test_fuzz_arbitrary_bytes(name) -> None:
    _fuzz_bytes(name, FAST_EXAMPLES)


@pytest.mark.parametrize("name", sorted(READERS))
def test_fuzz_mutated_files(name) -> None:
    _fuzz_mutations(name, FAST_EXAMPLES)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(READERS))
def test_fuzz_arbitrary_bytes_many(name) -> None:
    _fuzz_bytes(name, SLOW_EXAMPLES)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(READERS))
def test_fuzz_mutated_files_many(name) -> None:
    _fuzz_mutations(name, SLOW_EXAMPLES)
