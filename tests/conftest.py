"""Shared fixtures: seeded random generators and random physical parameter sets."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20231206)


def random_parameters(rng: np.random.Generator) -> TwoLinkParameters:
    """A random, physically plausible two-link arm (lengths 0.2-2 m, masses 0.1-5 kg)."""
    l1, l2 = rng.uniform(0.2, 2.0, size=2)
    return TwoLinkParameters(
        l1=l1, l2=l2,
        m1=rng.uniform(0.1, 5.0), m2=rng.uniform(0.1, 5.0),
        lc1=rng.uniform(0.05, 1.0) * l1, lc2=rng.uniform(0.05, 1.0) * l2,
        I1=rng.uniform(0.0, 2.0), I2=rng.uniform(0.0, 2.0),
        g=rng.uniform(0.0, 20.0),
    )


def random_springs(rng: np.random.Generator) -> tuple[Spring, Spring]:
    k = rng.uniform(0.0, 50.0, size=2)
    q0 = rng.uniform(-np.pi, np.pi, size=2)
    return Spring(k[0], q0[0]), Spring(k[1], q0[1])
