"""The experimentation schedule: hash probing over m configurations (docs/method.md, "Learning").

With increment ι_j the robot steps ``i ← (i + ι_j) mod m`` until every configuration has
been visited once, then ``j ← (j + 1) mod (m − 1)`` and continues, until each configuration
has n trials. Because m is prime, every increment 1 … m−1 visits all m configurations, so
each configuration is tried after many different previous pushes (which leave the casters
at different swivel angles).
"""

from __future__ import annotations

from pushlog.errors import PushlogError


def is_prime(n: int) -> bool:
    """Return whether ``n`` is a prime number."""
    if n < 2:
        return False
    k = 2
    while k * k <= n:
        if n % k == 0:
            return False
        k += 1
    return True


def next_prime(n: int) -> int:
    """Return the smallest prime ≥ ``n``."""
    while not is_prime(n):
        n += 1
    return n


def hash_probe_schedule(m: int, n: int) -> list[int]:
    """Return the order in which the m configurations are tried, n times each.

    Raises:
        PushlogError: if m is not prime (then some increments would skip configurations)
            or n < 1.
    """
    if not is_prime(m):
        raise PushlogError(
            f"number of push configurations m={m} is not prime; the hash-probing schedule "
            f"needs a prime m (the nearest is {next_prime(m)}): pass --configs {next_prime(m)}"
        )
    if n < 1:
        raise PushlogError(f"trials per configuration must be >= 1, got {n}")
    order: list[int] = []
    i, j = 0, 0
    for _ in range(n):
        increment = 1 + j if m > 1 else 1
        for _ in range(m):
            order.append(i)
            i = (i + increment) % m
        if m > 1:
            j = (j + 1) % (m - 1)
    return order
