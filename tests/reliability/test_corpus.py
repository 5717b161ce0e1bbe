"""A seeded corpus of 150 bad inputs through the CLI: each exits 0 or with one error line.

The bigger corpus runs with ``make fuzz`` (tests/reliability/corpus.py).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from tests.reliability.corpus import make_cases, run_case

SIZE, SEED = 150, 15


def test_the_corpus_holds_no_traceback_no_hang_and_no_multi_line_error(tmp_path: Path) -> None:
    cases = make_cases(tmp_path, SIZE, SEED)
    assert len(cases) == SIZE
    families = Counter(case.name.split("/")[0] for case in cases)
    assert set(families) >= {"log", "message", "metadata", "robot", "scenario", "flags"}
    outcomes = [run_case(case, timeout_s=60.0) for case in cases]
    bad = [f"{o.kind}: {o.case.name} {o.case.args}: {o.detail}" for o in outcomes if o.kind != "ok"]
    assert not bad, "\n".join(bad)
    # the corpus is bad input: most of it must be refused, not pass as good
    assert sum(o.status == 1 for o in outcomes) > SIZE // 2
