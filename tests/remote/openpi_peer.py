"""openpi's websocket policy protocol, written here from its published description and
independent of the rig's C++ code: the test peer of the `websocket` kind and of
`ems serve` (Debian's python3-websockets 10.4 and python3-msgpack 1.0.3; no numpy).

NumPy arrays travel as msgpack maps {b"__ndarray__": True, b"data": raw bytes,
b"dtype": "<f4" | "<f8" | "|u1", b"shape": [...]}, as openpi's msgpack_numpy packs them.
Here an array is an `Array` (dtype, shape, flat list of values), packed with struct.
"""
import struct

import msgpack

# dtype string -> struct format letter (little-endian).
FORMATS = {"|u1": "B", "<f4": "f", "<f8": "d", "<i8": "q", "<i4": "i"}


class Array:
    def __init__(self, dtype, shape, values):
        count = 1
        for dimension in shape:
            count *= dimension
        if len(values) != count:
            raise ValueError("%d values for shape %s" % (len(values), shape))
        self.dtype, self.shape, self.values = dtype, list(shape), list(values)

    def tobytes(self):
        return struct.pack("<%d%s" % (len(self.values), FORMATS[self.dtype]), *self.values)

    def __eq__(self, other):
        return (isinstance(other, Array) and self.dtype == other.dtype and self.shape == other.shape
                and self.tobytes() == other.tobytes())

    def __repr__(self):
        return "Array(%s, %s, %s...)" % (self.dtype, self.shape, self.values[:8])


def _default(value):
    if isinstance(value, Array):
        return {b"__ndarray__": True, b"data": value.tobytes(), b"dtype": value.dtype, b"shape": value.shape}
    raise TypeError("cannot pack %r" % type(value))


def _object_hook(map_):
    if b"__ndarray__" in map_ or "__ndarray__" in map_:
        get = lambda key: map_[key.encode()] if key.encode() in map_ else map_[key]
        dtype, shape, data = get("dtype"), get("shape"), get("data")
        if isinstance(dtype, bytes):
            dtype = dtype.decode()
        letter = FORMATS[dtype]
        count = len(data) // struct.calcsize(letter)
        return Array(dtype, shape, struct.unpack("<%d%s" % (count, letter), data))
    return map_


def pack(value):
    return msgpack.packb(value, default=_default, use_bin_type=True)


def unpack(data):
    return msgpack.unpackb(data, object_hook=_object_hook, raw=False, strict_map_key=False)


def key(map_, name):
    """A map's value by key, whether the key travelled as str or bytes."""
    if name in map_:
        return map_[name]
    return map_[name.encode()]
