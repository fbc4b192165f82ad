"""The tournament against a linear scan: exhaustive for up to four candidates of two-bit keys,
seeded random for more; its latency; its refused parameters."""

import itertools
import re

import numpy as np
import pytest
from amaranth.lib import data

from hdl.tournament import Tournament
from tests.rtl import run_pipeline


KEY_BITS = 2
#: ``tag`` travels with the key: each candidate carries its index.
LAYOUT = data.StructLayout({"key": KEY_BITS, "valid": 1, "tag": 4})


def scan(candidates, pick):
    """The winner of [(key, valid)] by a linear scan, as (key, valid, index): the first valid
    candidate of the best key; candidate 0, invalid, where none is valid."""
    valid = [i for i, (_, v) in enumerate(candidates) if v]
    if not valid:
        return candidates[0][0], 0, 0
    best = (min if pick == "min" else max)(candidates[i][0] for i in valid)
    return best, 1, next(i for i in valid if candidates[i][0] == best)


def rtl_tournament(count, pick, rounds):
    """The hardware's winner, as (key, valid, index), for each of ``rounds``, one a clock."""
    dut = Tournament(layout=LAYOUT, count=count, pick=pick)
    inputs = [[(field, value) for i, (key, valid) in enumerate(candidates)
               for field, value in ((dut.candidates[i].key, key),
                                    (dut.candidates[i].valid, valid),
                                    (dut.candidates[i].tag, i))]
              for candidates in rounds]
    got = run_pipeline(dut, inputs, {"key": dut.best.key, "valid": dut.best.valid,
                                     "tag": dut.best.tag}, dut.latency)
    return [(out["key"], out["valid"], out["tag"]) for out in got]


@pytest.mark.parametrize("pick", ["min", "max"])
@pytest.mark.parametrize("count", [1, 2, 3, 4])
def test_every_input(count, pick):
    one = list(itertools.product(range(1 << KEY_BITS), (0, 1)))
    rounds = list(itertools.product(one, repeat=count))
    assert rtl_tournament(count, pick, rounds) == [scan(c, pick) for c in rounds]


@pytest.mark.parametrize("pick", ["min", "max"])
@pytest.mark.parametrize("count", [5, 6, 7, 9, 12])
def test_random_inputs(count, pick):
    rng = np.random.default_rng(count)
    keys = rng.integers(0, 1 << KEY_BITS, (600, count))
    valid = rng.random((600, count)) < rng.choice([0.1, 0.5, 0.9], (600, 1))
    rounds = [list(zip(k.tolist(), v.astype(int).tolist())) for k, v in zip(keys, valid)]
    assert rtl_tournament(count, pick, rounds) == [scan(c, pick) for c in rounds]


def test_latency():
    # Two cycles a level, the last choice combinational.
    assert [Tournament.latency_for(layout=LAYOUT, count=n, pick="min")
            for n in range(1, 10)] == [1, 1, 3, 3, 5, 5, 5, 5, 7]


def test_refuses_bad_parameters():
    no_valid = data.StructLayout({"key": 4, "flag": 1})
    with pytest.raises(ValueError, match=r"^a tournament's candidate must be a StructLayout "
                                         r"with a key and a one-bit valid, "
                                         rf"not {re.escape(repr(no_valid))}$"):
        Tournament.latency_for(layout=no_valid, count=2, pick="min")
    with pytest.raises(ValueError, match=r"^a tournament needs a positive integer of "
                                         r"candidates, not 0$"):
        Tournament.latency_for(layout=LAYOUT, count=0, pick="min")
    with pytest.raises(ValueError, match=r"^a tournament picks 'min' or 'max', "
                                         r"not 'median'$"):
        Tournament.latency_for(layout=LAYOUT, count=2, pick="median")
