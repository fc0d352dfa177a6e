#!/usr/bin/env python3
"""Writes the small IO fixtures under testdata/ (committed; rerun only to change them).

testdata/meshes/     valid files exercising format corners (polygons, strips, endianness, ...)
testdata/malformed/  files every reader must refuse with a typed error naming the file
"""
import os
import random
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "testdata")
GOOD = os.path.join(ROOT, "meshes")
BAD = os.path.join(ROOT, "malformed")

# A unit tetrahedron, outward-oriented.
TET_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def write(folder, name, data):
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def ply_header(fmt, vertex_props, n_v, face_props, n_f, extra=""):
    lines = ["ply", f"format {fmt} 1.0", "comment morphoseg test fixture", f"element vertex {n_v}"]
    lines += [f"property {t} {n}" for t, n in vertex_props]
    lines += [f"element face {n_f}"] + face_props
    return ("\n".join(lines) + "\n" + extra + "end_header\n").encode()


def good():
    # OBJ: a cube of quads, slashes, a negative index, a continuation, a missing mtllib.
    write(GOOD, "cube_quads.obj", """# cube with quads
mtllib missing.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vn 0 0 1
g cube
usemtl none
f 1/1/1 4/1/1 3/1/1 2/1/1
f 5//1 6//1 7//1 8//1
f 1 2 6 \\
  5
f -8 -4 -1 -5
f 2/1 3/1 7/1 6/1
f 3 4 8 7
""")
    # OFF: counts on the keyword line, comments, a colour after the indices, mixed polygon sizes.
    write(GOOD, "mixed_polygons.off", """OFF 6 5 0
# a closed pyramid over a quad base, plus an unreferenced vertex
0 0 0
1 0 0
1 1 0
0 1 0
0.5 0.5 1

9 9 9
4 0 3 2 1 255 0 0
3 0 1 4
3 1 2 4
3 2 3 4
3 3 0 4
""")
    # ASCII PLY tetrahedron with extra vertex properties.
    body = "".join(f"{x} {y} {z} 0 0 1\n" for x, y, z in TET_V)
    body += "".join(f"3 {a} {b} {c}\n" for a, b, c in TET_F)
    write(GOOD, "tet_ascii.ply", ply_header("ascii", [("float", "x"), ("float", "y"), ("float", "z"),
        ("float", "nx"), ("float", "ny"), ("float", "nz")], 4, ["property list uchar int vertex_indices"], 4).decode() + body)
    # Big-endian binary PLY with double coordinates, an extra face property and a comment element.
    head = ply_header("binary_big_endian", [("double", "x"), ("double", "y"), ("double", "z"), ("uchar", "flags")],
                      4, ["property uchar quality", "property list uint uint vertex_index"], 4,
                      extra="element material 1\nproperty list uchar uchar name\n")
    data = b"".join(struct.pack(">dddB", *v, 7) for v in TET_V)
    data += b"".join(struct.pack(">BIIII", 9, 3, *f) for f in TET_F)
    data += struct.pack(">B3s", 3, b"abc")
    write(GOOD, "tet_be.ply", head + data)
    # Little-endian PLY whose faces are one triangle strip (igea.ply's layout).
    strip_v = [(float(i // 2), float(i % 2), 0.0) for i in range(6)]
    strip = [0, 1, 2, 3, -1, 2, 3, 4, 5]
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 6\nproperty float x\nproperty float y\n"
            "property float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n").encode()
    data = b"".join(struct.pack("<fff", *v) for v in strip_v)
    data += struct.pack("<i", len(strip)) + struct.pack(f"<{len(strip)}i", *strip)
    write(GOOD, "strip.ply", head + data)
    # ASCII STL tetrahedron.
    text = "solid tet\n"
    for f in TET_F:
        text += "  facet normal 0 0 0\n    outer loop\n"
        text += "".join("      vertex {} {} {}\n".format(*TET_V[i]) for i in f)
        text += "    endloop\n  endfacet\n"
    write(GOOD, "tet_ascii.stl", text + "endsolid tet\n")
    # Binary STL whose header starts with "solid" (a classic trap).
    data = b"solid but actually binary".ljust(80, b" ") + struct.pack("<I", 4)
    for f in TET_F:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *TET_V[i]) for i in f) + b"\0\0"
    write(GOOD, "tet_solid_header.stl", data)


def bad():
    rng = random.Random(20261213)
    for ext in ["obj", "ply", "off", "stl"]:
        write(BAD, f"empty.{ext}", b"")
    write(BAD, "random_bytes.ply", bytes(rng.randrange(256) for _ in range(700)))
    write(BAD, "random_bytes.off", bytes(rng.randrange(256) for _ in range(700)))
    write(BAD, "random_bytes.dat", bytes(rng.randrange(256) for _ in range(300)))
    write(BAD, "unknown_format.xyz", "1 2 3\n4 5 6\n")
    # PLY
    tri_props = ["property list uchar int vertex_indices"]
    xyz = [("float", "x"), ("float", "y"), ("float", "z")]
    body = b"".join(struct.pack("<fff", *v) for v in TET_V)
    write(BAD, "ply_truncated_body.ply", ply_header("binary_little_endian", xyz, 4, tri_props, 4) + body
          + struct.pack("<Biii", 3, 0, 2, 1) + struct.pack("<Bi", 3, 0))
    write(BAD, "ply_count_exceeds_file.ply", ply_header("binary_little_endian", xyz, 4000000000, tri_props, 1) + body)
    write(BAD, "ply_ascii_count_exceeds_file.ply", ply_header("ascii", xyz, 10**15, tri_props, 1) + b"0 0 0\n")
    write(BAD, "ply_index_out_of_range.ply", ply_header("ascii", xyz, 3, tri_props, 1) + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")
    write(BAD, "ply_negative_index.ply", ply_header("binary_little_endian", xyz, 4, tri_props, 1) + body
          + struct.pack("<Biii", 3, 0, -1, 2))
    write(BAD, "ply_nan.ply", ply_header("ascii", xyz, 3, tri_props, 1) + b"0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")
    write(BAD, "ply_inf_binary.ply", ply_header("binary_little_endian", xyz, 4, tri_props, 0)
          + struct.pack("<fff", 0, 0, 0) * 3 + struct.pack("<fff", float("inf"), 0, 0))
    write(BAD, "ply_no_end_header.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n")
    write(BAD, "ply_non_utf8_header.ply", b"ply\nformat ascii 1.0\ncomment \xff\xfe\nelement vertex 0\nend_header\n")
    write(BAD, "ply_bad_number.ply", ply_header("ascii", xyz, 3, tri_props, 1) + b"0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n")
    write(BAD, "ply_negative_list_length.ply", ply_header("binary_little_endian", xyz, 4,
          ["property list char int vertex_indices"], 1) + body + struct.pack("<b", -5))
    # OFF
    write(BAD, "off_count_exceeds_file.off", "OFF\n1000000000 1 0\n0 0 0\n")
    write(BAD, "off_index_out_of_range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    write(BAD, "off_negative_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n")
    write(BAD, "off_infinite.off", "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n")
    write(BAD, "off_truncated.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n")
    write(BAD, "off_non_utf8.off", b"OFF\n3 1 0\n0 0 0\n1 \xc3\x28 0\n0 1 0\n3 0 1 2\n")
    write(BAD, "off_two_vertex_face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")
    write(BAD, "off_binary.off", "OFF BINARY\n")
    # OBJ
    write(BAD, "obj_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    write(BAD, "obj_zero_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    write(BAD, "obj_negative_too_far.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n")
    write(BAD, "obj_nan.obj", "v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n")
    write(BAD, "obj_non_utf8.obj", b"v 0 0 0\nv 1\xff 0 0\nv 0 1 0\nf 1 2 3\n")
    write(BAD, "obj_bad_number.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")
    write(BAD, "obj_two_vertex_face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n")
    write(BAD, "obj_short_vertex.obj", "v 0 0\n")
    # STL
    tri = struct.pack("<3f", 0, 0, 1) + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + b"\0\0"
    write(BAD, "stl_truncated.stl", b"\0" * 80 + struct.pack("<I", 1000) + tri * 2)
    write(BAD, "stl_count_exceeds_file.stl", b"\0" * 80 + struct.pack("<I", 0xFFFFFFFF) + tri)
    write(BAD, "stl_solid_header_truncated.stl", b"solid binary".ljust(80, b"\0") + struct.pack("<I", 3) + tri)
    write(BAD, "stl_nan.stl", b"\0" * 80 + struct.pack("<I", 1) + struct.pack("<3f", 0, 0, 1)
          + struct.pack("<9f", 0, 0, 0, float("nan"), 0, 0, 0, 1, 0) + b"\0\0")
    write(BAD, "stl_too_short.stl", b"\x01\x02\x03" * 10)
    write(BAD, "stl_ascii_unterminated.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n")
    write(BAD, "stl_ascii_bad_number.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 one 0\nendloop\nendfacet\nendsolid x\n")


if __name__ == "__main__":
    good()
    bad()
