"""The serialised-state format (fmus/common/state_format.py): plain arrays behind a checked header.

What must hold: a state written and read back is bit for bit the same (values, dtypes, shapes,
0-d scalars, strings); anything that is not such a blob (a pickle, truncated, padded, corrupted,
another format version, malformed entries) is refused with ``StateFormatError`` and a message
that says why, and never with another exception; ``check_state`` refuses names, shapes and
kinds that the declaration does not have.
"""
import hashlib
import pickle
import struct

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fmus.common.state_format import (HEADER_BYTES, MAGIC, StateError, StateFormatError, check_state, decode_state,
                                      encode_state, field)

ARRAYS = {"time": np.array(0.125), "x": np.linspace(-1.0, 2.0, 12).reshape(3, 4), "count": np.array(7, dtype=np.int64),
          "flags": np.array([[True, False], [False, True]]), "label": "modal", "empty": np.zeros((4, 0)),
          "special": np.array([np.nan, np.inf, -0.0, 5e-324])}
SIZES = {"blades": 4, "stations": 12}


def blob():
    return encode_state("1e4b-guid", "helicosim_rotor_b4_s12_abc", SIZES, ARRAYS)


def test_round_trip_is_bit_for_bit():
    d = decode_state(blob())
    assert (d.guid, d.model_identifier, d.sizes) == ("1e4b-guid", "helicosim_rotor_b4_s12_abc", SIZES)
    assert list(d.arrays) == list(ARRAYS)
    for name, value in ARRAYS.items():
        got = d.arrays[name]
        if isinstance(value, str):
            assert got == value
        else:
            assert got.dtype == value.dtype and got.shape == value.shape
            assert got.tobytes() == value.tobytes()      # NaN, -0.0 and denormals included
            assert got.flags.writeable
    assert encode_state(d.guid, d.model_identifier, d.sizes, d.arrays) == blob()


class _Payload:
    def __reduce__(self):
        return (print, ("unpickled",))


@pytest.mark.parametrize("data, message", [
    (pickle.dumps({"model": {"x": np.zeros(3)}}), "looks like a Python pickle"),
    (pickle.dumps(_Payload()), "looks like a Python pickle"),
    (b"", "shorter than the 56-byte header"),
    (b'{"time": 0.0}' * 10, "no helicosim header"),
    (blob()[:-1], "length mismatch"),
    (blob() + b"\0", "length mismatch"),
    (blob()[:HEADER_BYTES + 3], "length mismatch"),
])
def test_what_is_not_a_state_is_refused_with_the_reason(data, message):
    with pytest.raises(StateFormatError, match=message):
        decode_state(data)


def _rewritten(payload: bytes, version: int = 1) -> bytes:
    """A blob with a valid header (length and checksum) around an arbitrary body."""
    prefix = struct.pack("<8sIIQ32s", MAGIC, version, 0, HEADER_BYTES + len(payload), hashlib.sha256(payload).digest())
    return prefix + payload


def test_corruption_other_version_and_malformed_bodies_are_refused():
    good = bytearray(blob())
    good[-5] ^= 0x01
    with pytest.raises(StateFormatError, match="checksum mismatch"):
        decode_state(bytes(good))
    body = blob()[HEADER_BYTES:]
    with pytest.raises(StateFormatError, match="format version 2"):
        decode_state(_rewritten(body, version=2))
    with pytest.raises(StateFormatError, match="truncated state"):
        decode_state(_rewritten(body[:-8]))            # checksum valid, last entry cut short
    with pytest.raises(StateFormatError, match="after its last entry"):
        decode_state(_rewritten(body + b"\0\0"))
    # an entry whose byte count does not fit its shape, a repeated name, a bool byte of 2
    def one(name=b"x", kind=1, shape=(2,), data=b"\0" * 16):
        head = struct.pack("<H", 4) + b"guid" + struct.pack("<H", 2) + b"id" + struct.pack("<H", 0)
        entry = struct.pack("<H", len(name)) + name + struct.pack(f"<BB{len(shape)}QQ", kind, len(shape), *shape,
                                                                  len(data)) + data
        return head, entry
    head, entry = one(data=b"\0" * 8)
    with pytest.raises(StateFormatError, match="do not hold"):
        decode_state(_rewritten(head + struct.pack("<I", 1) + entry))
    head, entry = one()
    with pytest.raises(StateFormatError, match="malformed or repeated"):
        decode_state(_rewritten(head + struct.pack("<I", 2) + entry + entry))
    head, entry = one(kind=3, shape=(2,), data=b"\x01\x02")
    with pytest.raises(StateFormatError, match="boolean bytes"):
        decode_state(_rewritten(head + struct.pack("<I", 1) + entry))
    head, entry = one(kind=9)
    with pytest.raises(StateFormatError, match="unknown kind"):
        decode_state(_rewritten(head + struct.pack("<I", 1) + entry))
    head, entry = one(name=b"__reduce__()")
    with pytest.raises(StateFormatError, match="malformed"):
        decode_state(_rewritten(head + struct.pack("<I", 1) + entry))


@settings(max_examples=300, deadline=None)
@given(cut=st.integers(0, 10_000), flip=st.integers(0, 10_000), bit=st.integers(0, 7), keep_checksum=st.booleans())
def test_damaged_blobs_only_ever_raise_the_format_error(cut, flip, bit, keep_checksum):
    """Truncation at any point and any single flipped bit, with the header's checksum and length
    rewritten to match (so that the body parser itself is exercised) or not."""
    data = bytearray(blob())
    data = data[: cut % (len(data) + 1)]
    if data:
        data[flip % len(data)] ^= 1 << bit
    if keep_checksum and len(data) >= HEADER_BYTES:
        data = bytearray(_rewritten(bytes(data[HEADER_BYTES:])))
    try:
        decode_state(bytes(data))
    except StateFormatError:
        pass


def test_check_state_refuses_what_the_declaration_does_not_have():
    decl = {"x": field(3), "n": field(kind="int64"), "on": field(2, kind="bool"), "label": field(kind="str")}
    good = {"x": np.zeros(3), "n": np.array(2, dtype=np.int64), "on": np.zeros(2, bool), "label": "a"}
    out = check_state(good, decl)
    assert out["x"] is not good["x"] and np.array_equal(out["x"], good["x"])
    cases = [({**good, "y": np.zeros(1)}, r"not declared by this instance \['y'\]"),
             ({k: v for k, v in good.items() if k != "n"}, r"missing \['n'\]"),
             ({**good, "x": np.zeros(4)}, r"'x': shape \(4,\), but this instance declares float64 array of shape \(3,\)"),
             ({**good, "x": np.zeros(3, dtype=np.float32)}, r"'x': float32"),
             ({**good, "n": np.array(2.0)}, r"'n': float64, but this instance declares int64"),
             ({**good, "label": np.array(1.0)}, r"'label': float64, but this instance declares text"),
             ({**good, "x": [0.0, 0.0, 0.0]}, r"'x': list"),
             ([("x", 1)], "expected a mapping")]
    for state, message in cases:
        with pytest.raises(StateError, match=message):
            check_state(state, decl)


def test_encoding_refuses_values_that_are_not_plain_arrays():
    with pytest.raises(StateError, match="'obj': dict"):
        encode_state("g", "m", {}, {"obj": {"a": 1}})
    with pytest.raises(StateError, match="'obj': ndarray object"):
        encode_state("g", "m", {}, {"obj": np.array([None, 1], dtype=object)})
    with pytest.raises(StateError, match="entry name"):
        encode_state("g", "m", {}, {"os.system('x')": np.zeros(1)})
