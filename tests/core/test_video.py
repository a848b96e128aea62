"""Reading frames ahead in a background thread: same items, same order, same errors, and it stops."""
from __future__ import annotations

import threading
import time

import pytest

from facedrive_addon.core.video import read_ahead


def _threads():
    return [t for t in threading.enumerate() if t.name == "facedrive-read-ahead"]


def test_items_and_order_are_those_of_the_source():
    assert list(read_ahead(iter(range(100)), depth=3)) == list(range(100))
    assert list(read_ahead(iter([]))) == []
    assert not _threads()


def test_an_error_in_the_source_reaches_the_caller_after_the_good_items():
    def source():
        yield 1
        yield 2
        raise ValueError("frame 3 is broken")

    got = []
    with pytest.raises(ValueError, match="frame 3 is broken"):
        for x in read_ahead(source()):
            got.append(x)
    assert got == [1, 2]
    assert not _threads()


def test_closing_early_stops_the_thread_and_closes_the_source():
    closed = threading.Event()

    def source():
        try:
            for i in range(10 ** 9):
                yield i
        finally:
            closed.set()

    it = read_ahead(source(), depth=2)
    assert [next(it) for _ in range(5)] == [0, 1, 2, 3, 4]
    it.close()
    assert closed.wait(2.0)
    deadline = time.monotonic() + 2.0
    while _threads() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not _threads()
