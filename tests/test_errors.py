"""The one way numbers are written in messages, help and documentation (tethersat.errors)."""

import math

from hypothesis import given
from hypothesis import strategies as st

from tethersat.errors import interval_text, number_text


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_number_text_reads_back_within_a_millionth(x):
    y = float(number_text(x))
    assert y == x or abs(y - x) <= 1e-6 * abs(x)


def test_bounds_read_as_written():
    # the values of the issue that lost digits: 120000.00000001 read "12", 1e6 m "1 m"
    assert number_text(120000.00000001) == "120000"
    assert number_text(999999.9999999999) == "1000000"
    assert number_text(1e6) == "1e6"
    assert number_text(1.5e-6) == "1.5e-6"
    assert number_text(120000.0) == "120000"
    assert number_text(7.292115e-5) == "7.292115e-5"
    assert number_text(math.pi) == "3.141593"
    assert interval_text(100.0, 1e6) == "[100, 1e6]"
    assert interval_text(0.0, None, low_open=True) == "(0, inf)"
