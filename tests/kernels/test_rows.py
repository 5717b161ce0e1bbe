"""Row tables: global indices stay, released blocks are freed, nothing is copied."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.kernels.rows import RowTable


def test_rows_keep_their_global_index_and_released_blocks_are_freed():
    table = RowTable(3)
    for k in range(10_000):
        table.append(np.array([k, 2.0 * k, -k], dtype=float))
        table.release_before(k - 5)  # a user that looks at most 5 rows back
        for j in range(max(0, k - 5), k + 1):
            assert table.row(j)[0] == j
    assert len(table) == 10_000
    assert table.capacity <= 2048  # one or two blocks, not the session
    assert table.start > 8_000
    assert table.view[0, 0] == table.start and table.last[1] == 2.0 * 9_999
    with pytest.raises(IndexError, match="kept rows are"):
        table.row(table.start - 1)


def test_rows_accumulate_when_nothing_is_released():
    table = RowTable(1)
    first = None
    for k in range(5000):
        table.append(np.array([float(k)]))
        if k == 0:
            first = table.row(0)
    assert table.start == 0 and table.capacity >= 5000
    assert np.array_equal(table.view[:, 0], np.arange(5000.0))
    assert first is not None and first[0] == 0.0  # a row is never moved
