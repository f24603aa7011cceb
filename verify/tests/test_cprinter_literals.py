"""The C printer's literals (derive/codegen/cprinter.py): shortest text that round-trips to the nearest
value of the precision, and no literal at all for a value the precision cannot hold (NaN, inf, beyond
FLT_MAX in float): the emitter stops instead of writing 'inff' into a header."""
from __future__ import annotations

import math
import struct

import pytest

from derive.codegen.cprinter import PRECISIONS


@pytest.mark.parametrize("value", [0.1, 1.0 / 3.0, 4.23792, 69.44444444444444, 1e-30, 3.0e38, -2.5])
def test_float_literal_round_trips_to_the_nearest_float(value):
    text = PRECISIONS["float"].literal(value)
    assert text.endswith("f")
    nearest = struct.unpack("f", struct.pack("f", value))[0]
    assert struct.unpack("f", struct.pack("f", float(text[:-1])))[0] == nearest


@pytest.mark.parametrize("value", [0.1, 1.0 / 3.0, 5e-324, 1.7976931348623157e308])
def test_double_literal_round_trips(value):
    assert float(PRECISIONS["double"].literal(value)) == value


@pytest.mark.parametrize("name,value", [("float", math.inf), ("float", -math.inf), ("float", math.nan),
                                        ("float", 1e39), ("double", math.inf), ("double", math.nan)])
def test_no_literal_for_a_value_the_precision_cannot_hold(name, value):
    with pytest.raises(ValueError, match="no finite"):
        PRECISIONS[name].literal(value)
