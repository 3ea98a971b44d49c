"""Helpers shared by the tests that check a report section's numbers are computed."""

import re

import pytest

#: a number as it is printed in a section (integers, decimals, exponents)
_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _flatten(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _flatten(v)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _flatten(v)
    elif isinstance(x, (int, float)):
        yield float(x)


@pytest.fixture
def printed_numbers():
    """``printed_numbers(text)``: every number token printed in a Markdown text."""
    return _NUMBER.findall


@pytest.fixture
def summary_values():
    """``summary_values(nested)``: every int / float in nested dicts and lists."""
    return lambda nested: list(_flatten(nested))
