"""A step's records as one structured type, against the records packed message by message."""

from __future__ import annotations

import numpy as np

from coordtool.logs.mcap_records import message_records
from coordtool.logs.run_layouts import joint_state_layout, pose_stamped_layout, tf_layout
from coordtool.logs.step_records import step_layout, step_records, steps_records
from tests.logs.run_oracle import laid_out


def _columns(layout, k: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    cols = {}
    for name, (_, kind, count) in layout.slots.items():
        if kind == "<f8":
            cols[name] = rng.normal(size=(k, count))
        else:
            cols[name] = rng.integers(0, 2**31 - 1, size=(k, count))
    return cols


def test_a_step_is_its_messages_records_back_to_back() -> None:
    rng = np.random.default_rng(0)
    layouts = [
        joint_state_layout(["a", "bb", "ccc"]),
        pose_stamped_layout("world"),
        tf_layout([("world", "x/base"), ("x/base", "x/arm")]),
    ]
    channels = [3, 7, 12]
    k = 9
    t = rng.integers(0, 2**62, size=k)
    step = step_layout(list(zip(channels, layouts, strict=True)))
    out = laid_out(step, t)
    expected = []
    for i, (ch, layout) in enumerate(zip(channels, layouts, strict=True)):
        cols = _columns(layout, k, rng)
        for name, values in cols.items():
            out[f"{i}.{name}"] = values.reshape(k, -1) if values.shape[1] > 1 else values[:, 0]
        expected.append(message_records(ch, t, layout.pack(cols)))
    np.testing.assert_array_equal(step.bytes_of(out), np.concatenate(expected, axis=1))
    assert step.sizes.tolist() == [r.shape[1] for r in expected]
    assert step.channel_ids.tolist() == channels
    present = [None, rng.random(k) < 0.5, None]
    got = steps_records(t, step.channel_ids, step.bytes_of(out), step.sizes, present)
    want = step_records(t, channels, expected, present)
    for field in ("blob", "step_bytes", "t_ns", "channel_ids", "present", "offsets"):
        np.testing.assert_array_equal(getattr(got, field), getattr(want, field))


def test_every_message_present_is_all_true_masks() -> None:
    """present all None (no mask made) gives the records of masks all True."""
    rng = np.random.default_rng(1)
    widths = np.array([5, 3, 8])
    k = 7
    full = rng.integers(0, 256, size=(k, widths.sum()), dtype=np.uint8)
    t, channels = np.arange(k) * 10, np.array([4, 2, 9])
    got = steps_records(t, channels, full, widths, [None] * 3)
    want = steps_records(t, channels, full, widths, [np.ones(k, bool)] * 3)
    for field in ("blob", "step_bytes", "t_ns", "channel_ids", "present", "offsets"):
        g, w = getattr(got, field), getattr(want, field)
        assert g.dtype == w.dtype and g.shape == w.shape, field
        np.testing.assert_array_equal(g, w)


def test_offsets_are_where_each_field_is_written() -> None:
    layouts = [joint_state_layout(["a", "bb"]), tf_layout([("world", "x/base")])]
    step = step_layout(list(zip([1, 2], layouts, strict=True)))
    names = list(step.dtype.names or ())
    for name, at in zip(names, step.offsets(names), strict=True):
        out = np.zeros(1, dtype=step.dtype)
        out[name] = 7
        written = np.flatnonzero(step.bytes_of(out)[0])
        size = step.dtype.fields[name][0].itemsize
        assert written.size and at <= written.min() and written.max() < at + size, name
