from collections import Counter

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushlog.errors import PushlogError
from pushlog.stages.schedule import hash_probe_schedule, is_prime, next_prime

PRIMES = [p for p in range(2, 60) if is_prime(p)]


@given(st.sampled_from(PRIMES), st.integers(1, 8))
def test_every_configuration_n_times(m: int, n: int) -> None:
    order = hash_probe_schedule(m, n)
    assert len(order) == m * n
    assert Counter(order) == dict.fromkeys(range(m), n)
    # each block of m visits covers every configuration once
    for b in range(n):
        assert sorted(order[b * m : (b + 1) * m]) == list(range(m))


def test_known_order_m7() -> None:
    order = hash_probe_schedule(7, 3)
    assert order[:7] == [0, 1, 2, 3, 4, 5, 6]  # increment 1
    assert order[7:14] == [0, 2, 4, 6, 1, 3, 5]  # increment 2
    assert order[14:21] == [0, 3, 6, 2, 5, 1, 4]  # increment 3


def test_predecessors_vary() -> None:
    # a configuration is tried after different previous configurations across rounds
    order = hash_probe_schedule(7, 6)
    before = {c: {order[k - 1] for k in range(1, len(order)) if order[k] == c} for c in range(7)}
    assert all(len(prev) >= 4 for prev in before.values())


def test_not_prime_is_an_error_with_the_fix() -> None:
    with pytest.raises(PushlogError, match=r"m=8 is not prime.*--configs 11"):
        hash_probe_schedule(8, 2)
    assert next_prime(8) == 11
