"""LZF decompression (the codec of PCL's ``binary_compressed`` PCD data).

An LZF stream is a sequence of runs, each introduced by a control byte ``c``:

* ``c < 32``: a literal run — the next ``c + 1`` bytes are copied to the output;
* otherwise a back-reference: length ``c >> 5`` (7 means "7 plus the next byte"), plus 2 bytes are
  copied from ``((c & 31) << 8) + next byte + 1`` bytes back in the output (the copy may overlap
  what it writes, repeating a short pattern).
"""

from __future__ import annotations


class LZFError(ValueError):
    """The stream is not valid LZF, or does not decompress to the expected size."""


def lzf_decompress(data: bytes, expected_size: int) -> bytes:
    """The ``expected_size`` bytes that LZF stream ``data`` decompresses to; any inconsistency (a run
    past the end of the input, a reference before the start of the output, the wrong output size)
    raises :class:`LZFError`."""
    out = bytearray()
    ip, n = 0, len(data)
    while ip < n:
        ctrl = data[ip]
        ip += 1
        if ctrl < 32:
            length = ctrl + 1
            if ip + length > n:
                raise LZFError("literal run past the end of the input")
            out += data[ip:ip + length]
            ip += length
        else:
            length = ctrl >> 5
            if length == 7:
                if ip >= n:
                    raise LZFError("back-reference length past the end of the input")
                length += data[ip]
                ip += 1
            if ip >= n:
                raise LZFError("back-reference offset past the end of the input")
            distance = ((ctrl & 31) << 8) + data[ip] + 1
            ip += 1
            length += 2
            ref = len(out) - distance
            if ref < 0:
                raise LZFError("back-reference before the start of the output")
            if distance >= length:
                out += out[ref:ref + length]
            else:  # overlapping copy: the last `distance` bytes repeat
                pattern = bytes(out[ref:])
                out += (pattern * (length // distance + 1))[:length]
        if len(out) > expected_size:
            raise LZFError(f"decompresses to more than the {expected_size} bytes declared")
    if len(out) != expected_size:
        raise LZFError(f"decompresses to {len(out)} bytes, {expected_size} declared")
    return bytes(out)
