"""--tf-rate's one rule (logs.run_topics.check_tf_rate) against what the /tf writer can take."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coordtool.errors import BadConfigError
from coordtool.logs.run_topics import MIN_TF_RATE_HZ, check_tf_rate
from coordtool.logs.tf_packer import published_steps

INT64_MAX = 2**63 - 1


def test_the_least_rate_has_a_period_that_fits_int64_nanoseconds() -> None:
    """The least rate taken gives the writer a period it can hold; the float below it is
    refused, as are rates whose period would not fit at all."""
    check_tf_rate(MIN_TF_RATE_HZ)
    assert 1e9 / MIN_TF_RATE_HZ < INT64_MAX
    t_s = np.arange(5) * 0.5
    steps, t_ns = published_steps(t_s, MIN_TF_RATE_HZ, t0_ns=7)
    assert steps.tolist() == [0, 4]  # the first and the last step only
    assert t_ns.tolist() == [7, 7 + 2_000_000_000]
    for rate in (math.nextafter(MIN_TF_RATE_HZ, 0.0), 1e9 / INT64_MAX / 2, 1e-300, 5e-324):
        with pytest.raises(BadConfigError, match=rf"^--tf-rate {rate}: expected a positive"):
            check_tf_rate(rate)
