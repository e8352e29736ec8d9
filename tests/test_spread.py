import math

import pytest

from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread


def test_spread_counts_none_and_rejects_nan():
    entry = spread([3.0, None, 1.0, 2.0])
    assert (entry["median"], entry["min"], entry["max"]) == (2.0, 1.0, 3.0)
    assert entry["n"] == 4 and entry["n_none"] == 1
    assert format_spread(entry) == "2 [1–3], 1 of 4 none"
    assert spread([None, None])["median"] is None
    assert format_spread(spread([None])) == "none of 1"
    with pytest.raises(ValueError, match="NaN"):
        spread([1.0, math.nan])


def test_rate_and_starts():
    assert rate([True, False, True, True]) == {"holds": 3, "n": 4, "fraction": 0.75}
    with pytest.raises(ValueError, match="no starts"):
        rate([])
    starts = PerturbedStarts(n=3, jitter=1e-6, first_seed=5)
    assert list(starts.seeds) == [5, 6, 7]
    assert starts.overrides() == {"initial_position_jitter": 1e-6}
    for bad in ({"n": 0}, {"jitter": -1.0}, {"jitter": math.nan}, {"first_seed": -1}):
        with pytest.raises(ValueError, match="PerturbedStarts"):
            PerturbedStarts(**bad)
