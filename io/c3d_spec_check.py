#!/usr/bin/env python3
"""Checks a C3D file against the C3D File Format User Guide (c3d.org), independently of
mocap's C++ reader: python3's standard library only (struct, json).

usage: c3d_spec_check.py FILE.c3d EXPECTED.json

It checks the header block, the parameter section (walked record by record by the offsets the
file gives), the POINT, ANALOG, TRIAL and MANUFACTURER parameters, the size of the data section,
and that the points it decodes equal EXPECTED.json:

  {"points": 27, "frames": 300, "first_frame": 18, "rate": 262, "scale": -0.05, "units": "mm",
   "labels": ["LASI", ...],
   "samples": [{"frame": 0, "point": 3, "gap": false, "xyz_mm": [x, y, z],
                "cameras": MASK, "residual": STEPS}, {"frame": 7, "point": 4, "gap": true}, ...]}

(frame: index from the first frame; cameras: the high byte of the fourth word, residual: its
low byte). Only Intel files with float storage, the kind mocap writes, are accepted. Exit 0 when
everything holds, 1 with the failures listed otherwise.
"""

import json
import struct
import sys

BLOCK = 512


class Failures:
    def __init__(self):
        self.items = []

    def check(self, ok, message):
        if not ok:
            self.items.append(message)
        return ok


def f32(value):
    """value rounded to a 32-bit float, as the file stores it."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


def word(data, number):
    """Header word `number` (1-based) as an unsigned 16-bit integer."""
    return struct.unpack_from("<H", data, 2 * (number - 1))[0]


def header_float(data, number):
    """The float in header words `number` and `number + 1`."""
    return struct.unpack_from("<f", data, 2 * (number - 1))[0]


def walk_parameters(data, start, end, fail):
    """The records between start and end: {(GROUP, NAME): (type, dims, raw bytes)}."""
    groups, params = {}, []
    pos = start
    while pos + 2 <= end:
        name_len = abs(struct.unpack_from("<b", data, pos)[0])
        group_id = struct.unpack_from("<b", data, pos + 1)[0]
        if name_len == 0 or group_id == 0:
            break
        if not fail.check(pos + 2 + name_len + 2 <= end, "record at byte %d runs past the parameter section" % pos):
            break
        name = data[pos + 2:pos + 2 + name_len].decode("ascii", "replace").upper()
        offset_at = pos + 2 + name_len
        offset = struct.unpack_from("<h", data, offset_at)[0]
        body = offset_at + 2
        record_end = offset_at + offset if offset != 0 else end
        if not fail.check(offset >= 0 and record_end <= end, "record %s at byte %d: bad next-record offset %d" % (name, pos, offset)):
            break
        if group_id < 0:
            desc_len = data[body]
            fail.check(body + 1 + desc_len <= record_end, "group %s: description runs past its record" % name)
            groups[-group_id] = name
        else:
            kind = struct.unpack_from("<b", data, body)[0]
            ndims = data[body + 1]
            dims = list(data[body + 2:body + 2 + ndims])
            count = 1
            for d in dims:
                count *= d
            if not fail.check(kind in (-1, 1, 2, 4), "parameter %s: type %d" % (name, kind)):
                break
            first = body + 2 + ndims
            size = count * abs(kind)
            fail.check(first + size + 1 <= record_end, "parameter %s: data runs past its record" % name)
            raw = data[first:first + size]
            desc_len = data[first + size] if first + size < len(data) else 0
            fail.check(first + size + 1 + desc_len <= record_end, "parameter %s: description runs past its record" % name)
            params.append((group_id, name, kind, dims, raw))
        if offset == 0:
            break
        pos = record_end
    out = {}
    for group_id, name, kind, dims, raw in params:
        if fail.check(group_id in groups, "parameter %s: no group with id %d" % (name, group_id)):
            out[(groups[group_id], name)] = (kind, dims, raw)
    return out


def values(param):
    kind, dims, raw = param
    if kind == 2:
        return list(struct.unpack("<%dh" % (len(raw) // 2), raw))
    if kind == 4:
        return list(struct.unpack("<%df" % (len(raw) // 4), raw))
    if kind == 1:
        return list(raw)
    return None


def strings(param):
    kind, dims, raw = param
    if kind != -1:
        return None
    width = dims[0] if dims else 1
    if width == 0:
        return []
    text = raw.decode("ascii", "replace")
    return [text[k:k + width].rstrip(" \0") for k in range(0, len(text), width)]


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2])
        return 2
    data = open(argv[1], "rb").read()
    expected = json.load(open(argv[2]))
    fail = Failures()
    if not fail.check(len(data) >= BLOCK, "shorter than the header block"):
        return report(fail)

    # Header: byte 1 the parameter block, byte 2 0x50.
    param_block = data[0]
    fail.check(data[1] == 0x50, "header byte 2 is 0x%02x, expected 0x50" % data[1])
    fail.check(param_block >= 2, "parameter block %d" % param_block)
    points = word(data, 2)
    analog_per_frame = word(data, 3)
    first, last = word(data, 4), word(data, 5)
    scale = header_float(data, 7)
    data_start = word(data, 9)
    analog_samples = word(data, 10)
    rate = header_float(data, 11)
    fail.check(points == expected["points"], "header points %d, expected %d" % (points, expected["points"]))
    fail.check(analog_per_frame == 0 and analog_samples == 0, "header analog words %d %d, expected 0" % (analog_per_frame, analog_samples))
    fail.check(scale < 0, "header scale %g is not negative (float storage)" % scale)
    fail.check(scale == f32(expected["scale"]), "header scale %r, expected %r" % (scale, f32(expected["scale"])))
    fail.check(rate == f32(expected["rate"]), "header rate %r, expected %r" % (rate, expected["rate"]))
    fail.check(first == expected["first_frame"], "header first frame %d, expected %d" % (first, expected["first_frame"]))
    fail.check(last - first + 1 == expected["frames"], "header frames %d..%d, expected %d frames" % (first, last, expected["frames"]))
    fail.check(word(data, 150) == 0x3039, "header word 150 is 0x%04x, expected 0x3039" % word(data, 150))
    fail.check(word(data, 148) in (0, 0x3039), "header word 148 (label/range key) is 0x%04x" % word(data, 148))

    # Parameter section: 4-byte header, then the records.
    start = (param_block - 1) * BLOCK
    if not fail.check(start + 4 <= len(data), "the parameter section lies past the end of the file"):
        return report(fail)
    blocks, processor = data[start + 2], data[start + 3]
    fail.check(processor == 84, "processor type %d, expected 84 (Intel)" % processor)
    end = start + blocks * BLOCK
    if not fail.check(blocks > 0 and end <= len(data), "parameter section of %d blocks does not fit the file" % blocks):
        return report(fail)
    params = walk_parameters(data, start + 4, end, fail)

    def get(group, name):
        p = params.get((group, name))
        fail.check(p is not None, "no parameter %s:%s" % (group, name))
        return p

    used = get("POINT", "USED")
    if used:
        fail.check(values(used)[0] == points, "POINT:USED %s, header %d" % (values(used), points))
    p_scale = get("POINT", "SCALE")
    if p_scale:
        fail.check(p_scale[0] == 4 and values(p_scale)[0] == scale, "POINT:SCALE %s, header %r" % (values(p_scale), scale))
        fail.check(values(p_scale)[0] < 0, "POINT:SCALE is not negative")
    p_rate = get("POINT", "RATE")
    if p_rate:
        fail.check(values(p_rate)[0] == rate, "POINT:RATE %s, header %r" % (values(p_rate), rate))
    p_start = get("POINT", "DATA_START")
    if p_start:
        fail.check(values(p_start)[0] & 0xFFFF == data_start, "POINT:DATA_START %s, header %d" % (values(p_start), data_start))
    p_frames = get("POINT", "FRAMES")
    frames = expected["frames"]
    if p_frames:
        v = values(p_frames)[0]
        v = v & 0xFFFF if p_frames[0] == 2 else v
        fail.check(v == frames, "POINT:FRAMES %s, expected %d" % (v, frames))
    labels = []
    for suffix in [""] + [str(k) for k in range(2, 300)]:
        p = params.get(("POINT", "LABELS" + suffix))
        if p is None:
            break
        fail.check(len(p[1]) == 2, "POINT:LABELS%s is not a 2-D character array" % suffix)
        labels += strings(p) or []
    fail.check(labels[:points] == expected["labels"], "POINT:LABELS %s, expected %s" % (labels[:5], expected["labels"][:5]))
    p_units = get("POINT", "UNITS")
    if p_units:
        fail.check(strings(p_units) == [expected["units"]], "POINT:UNITS %s" % strings(p_units))
    fail.check(("POINT", "DESCRIPTIONS") in params, "no POINT:DESCRIPTIONS")
    a_used = get("ANALOG", "USED")
    if a_used:
        fail.check(values(a_used)[0] == 0, "ANALOG:USED %s" % values(a_used))
    get("ANALOG", "RATE")
    t_start, t_end = get("TRIAL", "ACTUAL_START_FIELD"), get("TRIAL", "ACTUAL_END_FIELD")
    if t_start and t_end:
        s = [x & 0xFFFF for x in values(t_start)]
        e = [x & 0xFFFF for x in values(t_end)]
        fail.check(s[0] + 65536 * s[1] == first and e[0] + 65536 * e[1] == last, "TRIAL range %s..%s" % (s, e))
    company = get("MANUFACTURER", "COMPANY")
    if company:
        fail.check(strings(company) == ["mocap"], "MANUFACTURER:COMPANY %s" % strings(company))
    get("MANUFACTURER", "SOFTWARE")

    # Data: per frame, per point, X Y Z and the fourth word, 4-byte floats.
    data_at = (data_start - 1) * BLOCK
    need = data_at + frames * points * 16
    if not fail.check(data_at >= end and need <= len(data), "data section needs bytes %d..%d, file has %d" % (data_at, need, len(data))):
        return report(fail)
    for s in expected["samples"]:
        at = data_at + (s["frame"] * points + s["point"]) * 16
        x, y, z, w = struct.unpack_from("<4f", data, at)
        where = "frame %d point %d" % (s["frame"], s["point"])
        if s["gap"]:
            fail.check(w < 0, "%s: fourth word %r, expected negative (gap)" % (where, w))
            continue
        if not fail.check(w >= 0 and w == int(w), "%s: fourth word %r, expected a non-negative integer" % (where, w)):
            continue
        fail.check([x, y, z] == [f32(v) for v in s["xyz_mm"]], "%s: %r, expected %r" % (where, [x, y, z], s["xyz_mm"]))
        fail.check(int(w) >> 8 == s["cameras"], "%s: camera mask %d, expected %d" % (where, int(w) >> 8, s["cameras"]))
        fail.check(int(w) & 0xFF == s["residual"], "%s: residual %d, expected %d" % (where, int(w) & 0xFF, s["residual"]))
    return report(fail)


def report(fail):
    for item in fail.items[:30]:
        print("c3d_spec_check: " + item)
    if fail.items:
        print("c3d_spec_check: %d failures" % len(fail.items))
        return 1
    print("c3d_spec_check: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
