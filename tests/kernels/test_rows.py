"""Row tables: global indices survive sliding, and released rows bound the memory."""

from __future__ import annotations

import numpy as np

from coordtool.kernels.rows import RowTable


def test_rows_keep_their_global_index_when_released_rows_are_reused():
    table = RowTable(3, capacity=8)
    for k in range(10_000):
        table.append(np.array([k, 2.0 * k, -k], dtype=float))
        table.release_before(k - 5)  # a user that looks at most 5 rows back
        for j in range(max(0, k - 5), k + 1):
            assert table.row(j)[0] == j
    assert len(table) == 10_000
    assert table.capacity <= 16  # it slid instead of growing
    assert table.start > 9_000
    assert table.view[0, 0] == table.start and table.last[1] == 2.0 * 9_999


def test_rows_grow_when_nothing_is_released():
    table = RowTable(1, capacity=1)
    for k in range(1000):
        table.append(np.array([float(k)]))
    assert table.start == 0 and table.capacity >= 1000
    assert np.array_equal(table.view[:, 0], np.arange(1000.0))
