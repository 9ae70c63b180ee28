"""The one memory guard: the budget, the refusal (a MemoryError and a ValueError), the override."""

from __future__ import annotations

import pytest

from vrr import memory

GIB = 1 << 30


def test_default_budget_is_a_fraction_of_what_is_available(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 10 * GIB)
    assert memory.budget_bytes() == pytest.approx(memory.MEMORY_FRACTION * 10 * GIB)
    memory.require(7.9 * GIB, "small work", "do less")  # inside: nothing happens
    with pytest.raises(memory.MemoryBudgetError) as info:
        memory.require(8.1 * GIB, "big work", "do less")
    message = str(info.value)
    assert "big work needs about 8.1 GiB" in message and "8.0 GiB budget" in message
    assert "80% of the memory available now" in message and message.endswith("do less")
    assert isinstance(info.value, MemoryError) and isinstance(info.value, ValueError)


def test_environment_sets_the_budget(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 1000 * GIB)
    monkeypatch.setenv(memory.ENV_BUDGET_GB, "0.5")
    assert memory.budget_bytes() == 0.5 * GIB
    with pytest.raises(MemoryError, match=r"the 0\.5 GiB budget \(VRR_MEMORY_GB\)"):
        memory.require(GIB, "work", "do less")


@pytest.mark.parametrize("text", ["lots", "0", "-2", "inf", "nan"])
def test_a_bad_environment_value_is_named(monkeypatch, text):
    monkeypatch.setenv(memory.ENV_BUDGET_GB, text)
    with pytest.raises(ValueError,
                       match=f"VRR_MEMORY_GB must be a number of GiB > 0, got '{text}'"):
        memory.budget_bytes()


def test_available_memory_is_read_from_the_system():
    assert memory.available_bytes() > 16 * (1 << 20)
