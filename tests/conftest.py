"""Fixtures for every test."""

from __future__ import annotations

import pytest
import torch


@pytest.fixture(autouse=True)
def restore_torch_threads():
    """Runs and benchmarks set torch's thread count (``threads: 1``, ``--threads 1``); the next test gets its own
    back."""
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)
