"""Same cell, seed and inputs: the same state, tick for tick, in this process and another."""

from __future__ import annotations

import json

from tests.sim_support import scripted_run


def test_two_runs_in_one_process_hash_the_same_tick_for_tick() -> None:
    """The scripted run twice over gives the same state hash at every sample."""
    first = scripted_run()
    assert len(first) > 40 and len(set(first)) == len(first)
    assert scripted_run() == first


def test_a_run_in_another_process_hashes_the_same(run_python) -> None:  # noqa: ANN001
    """A fresh interpreter (its own hash seed, import order) reproduces every hash."""
    here = scripted_run()
    done = run_python("import json; from tests.sim_support import scripted_run; "
                      "print(json.dumps(scripted_run()))")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == here
