#!/usr/bin/env python3
"""The bad-input sweep behind scripts/bad_input_sweep.sh (docs/fuzzing.md).

Builds small valid inputs (a tiny `hepaflow phantom`, its segmentation, centerlines, network, solve and
perfuse results, plus volumes and surfaces written here), derives a few hundred bad inputs from them by
class, runs every command on each with a time and memory limit, and classifies what happened:

  refused           exit 1, or a documented usage error (exit 2 from the option parser), naming the file
                    or the option
  refused-unnamed   exit 1, but the message names neither the file nor the option
  out-of-memory     exit 1 "out of memory" (the allocation, not a size check, stopped it)
  internal-error    exit 3 or "internal error": a bug
  crash             killed by a signal, or another exit code
  hang              still running at the time limit
  silent-accept     exit 0 on an input that must be refused
  accepted-warned   exit 0 with a warning on an input a user could mean (may-warn)
  accepted-quiet    exit 0 without a warning on a may-warn input
  ok / control-failed   the valid inputs (controls): they must run

Usage: bad_input_sweep.py HEPAFLOW WORK_DIR [--jobs N] [--timeout S] [--memory-kb KB] [--only CMD,...]
Only the standard library; nothing from the shared data folder.
"""

import argparse
import concurrent.futures
import csv
import gzip
import json
import math
import os
import random
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SAMPLE = REPO / "sample_data"


class Case:
    """One run: `hepaflow <argv>` in its own folder, what it must do, and what its message must name."""

    def __init__(self, command, input_class, what, argv, expect="refuse", names=None):
        self.command = command
        self.input_class = input_class
        self.what = what
        self.argv = [str(a) for a in argv]
        self.expect = expect  # refuse | warn | accept
        self.names = names  # a string the message must contain (file name or option); None: not checked


# --- small writers ---------------------------------------------------------------------------------


def write(path, data):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    path.write_bytes(data)
    return path


def garbage(n, seed=7):
    rng = random.Random(seed)
    return bytes(rng.randrange(256) for _ in range(n))


def nifti(shape, voxels, spacing=(1.0, 1.0, 1.0), magic=b"n+1\0", datatype=4, dims0=3, qform=1):
    """NIfTI-1 single file: int16 (datatype 4) or float32 (16) voxels, x fastest."""
    hdr = bytearray(348)
    struct.pack_into("<i", hdr, 0, 348)
    struct.pack_into("<8h", hdr, 40, dims0, shape[0], shape[1], shape[2], 1, 1, 1, 1)
    bitpix = 16 if datatype == 4 else 32
    struct.pack_into("<hh", hdr, 70, datatype, bitpix)
    struct.pack_into("<8f", hdr, 76, 1.0, spacing[0], spacing[1], spacing[2], 1, 1, 1, 1)
    struct.pack_into("<f", hdr, 108, 352.0)
    struct.pack_into("<ff", hdr, 112, 1.0, 0.0)
    struct.pack_into("<B", hdr, 123, 2)  # xyzt_units: mm
    struct.pack_into("<hh", hdr, 252, qform, 0)
    struct.pack_into("<3f", hdr, 256, 0.0, 0.0, 0.0)
    struct.pack_into("<3f", hdr, 268, 0.0, 0.0, 0.0)
    hdr[344:348] = magic
    fmt = "<%dh" % len(voxels) if datatype == 4 else "<%df" % len(voxels)
    return bytes(hdr) + b"\0\0\0\0" + struct.pack(fmt, *voxels)


def phantom_voxels(n=32, nan_fraction=0.0):
    """A liver block (100 HU) with a vessel tube (200 HU) along x through it, background -100 HU."""
    out = []
    rng = random.Random(3)
    for k in range(n):
        for j in range(n):
            for i in range(n):
                v = -100
                if 6 <= i < n - 6 and 6 <= j < n - 6 and 6 <= k < n - 6:
                    v = 100
                if (j - n // 2) ** 2 + (k - n // 2) ** 2 <= 9 and 3 <= i < n - 3:
                    v = 200
                if nan_fraction and rng.random() < nan_fraction:
                    v = float("nan")
                out.append(v)
    return out


def mha(shape, raw, fields=None, drop=()):
    header = {
        "ObjectType": "Image",
        "NDims": "3",
        "BinaryData": "True",
        "BinaryDataByteOrderMSB": "False",
        "CompressedData": "False",
        "TransformMatrix": "1 0 0 0 1 0 0 0 1",
        "Offset": "0 0 0",
        "ElementSpacing": "1 1 1",
        "DimSize": "%d %d %d" % tuple(shape),
        "ElementType": "MET_SHORT",
    }
    header.update(fields or {})
    lines = [f"{k} = {v}" for k, v in header.items() if k not in drop]
    lines.append("ElementDataFile = LOCAL")
    return ("\n".join(lines) + "\n").encode() + raw


def nrrd(shape, raw, fields=None, drop=()):
    header = {
        "type": "short",
        "dimension": "3",
        "space": "left-posterior-superior",
        "sizes": "%d %d %d" % tuple(shape),
        "space directions": "(1,0,0) (0,1,0) (0,0,1)",
        "kinds": "domain domain domain",
        "endian": "little",
        "encoding": "raw",
        "space origin": "(0,0,0)",
    }
    header.update(fields or {})
    lines = ["NRRD0004"] + [f"{k}: {v}" for k, v in header.items() if k not in drop]
    return ("\n".join(lines) + "\n\n").encode() + raw


def read_binary_stl(path):
    data = Path(path).read_bytes()
    (n,) = struct.unpack_from("<I", data, 80)
    index, verts, faces = {}, [], []
    for t in range(n):
        vals = struct.unpack_from("<12f", data, 84 + 50 * t)
        tri = []
        for c in range(3):
            p = vals[3 + 3 * c : 6 + 3 * c]
            if p not in index:
                index[p] = len(verts)
                verts.append(p)
            tri.append(index[p])
        faces.append(tri)
    return verts, faces


def fmt(x):
    return repr(float(x)) if isinstance(x, float) and math.isfinite(x) else ("%r" % x)


def surface_bytes(kind, verts, faces, declared_vertices=None):
    """(verts, faces) as STL (binary), ASCII STL, PLY, OBJ, legacy VTK or VTP; all ASCII but the STL."""
    nv = len(verts) if declared_vertices is None else declared_vertices
    if kind == "stl":
        out = bytearray(b"hepaflow bad-input sweep".ljust(80, b" "))
        out += struct.pack("<I", len(faces))
        for f in faces:
            pts = [verts[i] if 0 <= i < len(verts) else (0.0, 0.0, 0.0) for i in f]
            out += struct.pack("<3f", 0, 0, 0)
            for p in pts:
                out += struct.pack("<3f", *p)
            out += b"\0\0"
        return bytes(out)
    if kind == "ascii.stl":
        s = ["solid sweep"]
        for f in faces:
            s.append(" facet normal 0 0 0\n  outer loop")
            for i in f:
                p = verts[i] if 0 <= i < len(verts) else (0, 0, 0)
                s.append("   vertex %s %s %s" % tuple(fmt(c) for c in p))
            s.append("  endloop\n endfacet")
        s.append("endsolid sweep")
        return "\n".join(s).encode()
    if kind == "ply":
        s = ["ply", "format ascii 1.0", f"element vertex {nv}", "property float x", "property float y",
             "property float z", f"element face {len(faces)}", "property list uchar int vertex_indices",
             "end_header"]
        s += ["%s %s %s" % tuple(fmt(c) for c in p) for p in verts]
        s += ["3 %d %d %d" % tuple(f) for f in faces]
        return ("\n".join(s) + "\n").encode()
    if kind == "obj":
        s = ["v %s %s %s" % tuple(fmt(c) for c in p) for p in verts]
        s += ["f %d %d %d" % tuple(i + 1 for i in f) for f in faces]
        return ("\n".join(s) + "\n").encode()
    if kind == "vtk":
        s = ["# vtk DataFile Version 3.0", "sweep", "ASCII", "DATASET POLYDATA", f"POINTS {nv} float"]
        s += ["%s %s %s" % tuple(fmt(c) for c in p) for p in verts]
        s += [f"POLYGONS {len(faces)} {4 * len(faces)}"] + ["3 %d %d %d" % tuple(f) for f in faces]
        return ("\n".join(s) + "\n").encode()
    if kind == "vtp":
        pts = " ".join("%s %s %s" % tuple(fmt(c) for c in p) for p in verts)
        conn = " ".join("%d %d %d" % tuple(f) for f in faces)
        offs = " ".join(str(3 * (i + 1)) for i in range(len(faces)))
        return (
            '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n'
            f'<PolyData><Piece NumberOfPoints="{nv}" NumberOfPolys="{len(faces)}">\n'
            f'<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">{pts}</DataArray></Points>\n'
            f'<Polys><DataArray type="Int32" Name="connectivity" format="ascii">{conn}</DataArray>\n'
            f'<DataArray type="Int32" Name="offsets" format="ascii">{offs}</DataArray></Polys>\n'
            "</Piece></PolyData></VTKFile>\n"
        ).encode()
    raise ValueError(kind)


# What `convert --from TOOL` is given: the folder (Olufsen) or the deck file in it.
CONVERT_INPUT = {"olufsen": "olufsen", "svonedsolver": "svonedsolver/pv.in", "openbf": "openbf/pv.yaml"}

SURFACE_EXT = {"stl": ".stl", "ascii.stl": ".stl", "ply": ".ply", "obj": ".obj", "vtk": ".vtk", "vtp": ".vtp"}


def centerlines_vtp(lines, radius_name="MaximumInscribedSphereRadius", space="LPS"):
    """Polylines (lists of (x, y, z, r)) as an ASCII VTP with the radius point array."""
    pts, radii, conn, offs = [], [], [], []
    for line in lines:
        for p in line:
            conn.append(len(pts))
            pts.append(p[:3])
            radii.append(p[3])
        offs.append(len(conn))
    field = ""
    if space:
        field = ('<FieldData><Array type="String" Name="SPACE" NumberOfTuples="1" format="ascii">'
                 + " ".join(str(b) for b in space.encode()) + " 0</Array></FieldData>")
    radius = ""
    if radius_name:
        radius = (f'<PointData><DataArray type="Float64" Name="{radius_name}" format="ascii">'
                  + " ".join(fmt(r) for r in radii) + "</DataArray></PointData>")
    return (
        '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n'
        f"<PolyData>{field}<Piece NumberOfPoints=\"{len(pts)}\" NumberOfLines=\"{len(lines)}\">\n"
        + radius
        + '<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">'
        + " ".join("%s %s %s" % tuple(fmt(c) for c in p) for p in pts)
        + "</DataArray></Points>\n<Lines>"
        + '<DataArray type="Int32" Name="connectivity" format="ascii">' + " ".join(map(str, conn))
        + '</DataArray><DataArray type="Int32" Name="offsets" format="ascii">' + " ".join(map(str, offs))
        + "</DataArray></Lines></Piece></PolyData></VTKFile>\n"
    ).encode()


def y_centerlines(scale=1.0):
    """Two VMTK-style lines from one inlet: a 30 mm trunk (r 3) splitting into two 25 mm branches (r 2)."""
    trunk = [(0.0, 0.0, z * scale, 3.0 * scale) for z in [i * 0.5 for i in range(61)]]
    lines = []
    for side in (1, -1):
        branch = [(side * 0.4 * t * scale, 0.0, (30 + t) * scale, 2.0 * scale) for t in [i * 0.5 for i in range(1, 51)]]
        lines.append(trunk + branch)
    return lines


def mutate_text(text, old, new):
    assert old in text, (old, text[:200])
    return text.replace(old, new, 1)


# --- the valid base inputs -------------------------------------------------------------------------


def run_quiet(hepaflow, argv, cwd):
    result = subprocess.run([hepaflow, *argv, "--quiet"], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"bad_input_sweep: making the base inputs failed: hepaflow {' '.join(argv)}:\n{result.stderr}")


def make_base(hepaflow, base):
    base.mkdir(parents=True, exist_ok=True)
    run_quiet(hepaflow, ["phantom", "--output", "ph", "--size", "0.4", "--voxel-size", "1.2",
                         "--min-portal-vessels", "5", "--min-artery-vessels", "3"], base)
    seeds = {}
    for line in (base / "ph/truth/seeds.toml").read_text().splitlines():
        m = re.match(r"(\w+) = \[(.*)\]", line)
        if m and m.group(1) in ("portal_vein", "liver"):
            seeds.setdefault(m.group(1), m.group(2).replace(" ", ""))  # [seeds] comes before [windows_hu]
    run_quiet(hepaflow, ["segment", "--input", "ph/ct.nii.gz", "--output", "seg",
                         "--structure", f"portal_vein=150:400@{seeds['portal_vein']}",
                         "--structure", f"liver=65:400@{seeds['liver']}", "--tissue", "liver", "--qc=false"], base)
    run_quiet(hepaflow, ["centerlines", "--surface", "seg/portal_vein.stl", "--output", "cl.vtp"], base)
    run_quiet(hepaflow, ["graph", "--centerlines", "cl.vtp", "--output", "pv.network.json"], base)
    shutil.copy(SAMPLE / "params/dorv/portal_vein.toml", base / "params.toml")
    shutil.copy(SAMPLE / "inflow/dorv_portal_vein.csv", base / "inflow.csv")
    run_quiet(hepaflow, ["solve", "--network", "pv.network.json", "--params", "params.toml", "--inflow",
                         "inflow.csv", "--output", "solve", "--pvd-frames", "0", "--vtp=false"], base)
    for name in ("p1", "p2"):
        run_quiet(hepaflow, ["perfuse", "--terminals", "solve/terminals.csv", "--tissue", "seg/tissue.ply",
                             "--output", name, "--pictures=false"], base)
    hf = base / "hf"
    hf.mkdir(exist_ok=True)
    shutil.copy(base / "pv.network.json", hf / "network.json")
    shutil.copy(base / "params.toml", hf / "params.toml")
    shutil.copy(base / "inflow.csv", hf / "inflow.csv")
    for tool in ("olufsen", "svonedsolver", "openbf"):
        run_quiet(hepaflow, ["convert", "--from", "hepaflow", "--to", tool, "--input", "hf", "--output", tool], base)
    write(base / "targets.toml",
          '[[target]]\nvessel = 0\nlocation = "mid"\nquantity = "p_mean_mmHg"\nvalue = 9.0\nsd = 0.5\n\n'
          '[[free]]\nkey = "outlet.lrr"\nmin = 20\nmax = 80\nscale = "log"\n')
    write(base / "ranges.toml", '[[parameter]]\nkey = "outlet.lrr"\nmin = 40\nmax = 60\nscale = "log"\n')
    write(base / "case.toml",
          '[case]\nname = "sweep"\nworkspace = "ws"\n\n[input]\nnetworks = { portal_vein = "pv.network.json" }\n'
          'tissue = "seg/tissue.ply"\n\n[perfuse]\npictures = false\n\n[[scenario]]\nname = "a"\n'
          'portal_vein = { params = "params.toml", inflow = "inflow.csv" }\n')
    shape = (32, 32, 32)
    voxels = phantom_voxels()
    write(base / "vol.nii", nifti(shape, voxels))
    raw = struct.pack("<%dh" % len(voxels), *voxels)
    write(base / "vol.mha", mha(shape, raw))
    write(base / "vol.nrrd", nrrd(shape, raw))
    verts, faces = read_binary_stl(base / "seg/portal_vein.stl")
    for kind, ext in SURFACE_EXT.items():
        name = "surf_ascii.stl" if kind == "ascii.stl" else "surf" + ext
        write(base / name, surface_bytes(kind, verts, faces))
    write(base / "y.vtp", centerlines_vtp(y_centerlines()))
    write(base / "outlets.csv", "x_mm,y_mm,z_mm\n")
    return verts, faces


# --- the cases -------------------------------------------------------------------------------------


class Builder:
    def __init__(self, base, cases_dir, verts, faces):
        self.base = base
        self.dir = cases_dir
        self.verts = verts
        self.faces = faces
        self.cases = []

    def b(self, name):
        return str(self.base / name)

    def f(self, name, data):
        """A bad input file in the cases folder; returns its path."""
        return str(write(self.dir / "files" / name, data))

    def add(self, *args, **kw):
        self.cases.append(Case(*args, **kw))


def help_options(hepaflow, command):
    """The numeric options of a command, from its --help: [(flag, 'FLOAT'|'INT'|'UINT', n_values)]."""
    out = subprocess.run([hepaflow, command, "--help"], capture_output=True, text=True).stdout
    opts = []
    for m in re.finditer(r"^\s+(?:-\w,)?(--[\w-]+) (FLOAT|INT|UINT)(:[A-Z]+)?( \.\.\.)?", out, re.M):
        opts.append((m.group(1), m.group(2), bool(m.group(4))))
    return opts


# Options whose negative values mean something (coordinates, exponents, intensities, "-1 keeps all").
NEGATIVE_OK = {"--ks2-per-cm", "--qc-window-lo", "--qc-window-hi", "--inlet", "--min-exit-radii", "--air-hu",
               "--fat-hu", "--soft-tissue-hu", "--liver-hu", "--portal-hu", "--artery-hu", "--flow-min-ml-s",
               "--flow-max-ml-s", "--pressure-min-mmHg", "--pressure-max-mmHg", "--length-exponent",
               "--radius-exponent", "--seed",
               # the tree's Eh/r0 = ks1 exp(ks2 r0) + ks3 must be positive, not each term
               "--ks1-g-per-cm-s2", "--ks3-g-per-cm-s2"}


def option_cases(bld, hepaflow, command, valid_argv, skip=()):
    """Out-of-range and non-finite values in every numeric option of a command, on valid inputs."""
    for flag, kind, multi in help_options(hepaflow, command):
        if flag in skip:
            continue
        if kind == "FLOAT":
            values = [("nan", "refuse"), ("inf", "refuse"), ("-1", "warn" if flag in NEGATIVE_OK else "refuse"),
                      ("1e300", "warn")]
        else:
            values = [("-1", "warn" if flag in NEGATIVE_OK else "refuse"), ("1000000000", "warn"),
                      ("99999999999999999999", "refuse")]
        for value, expect in values:
            argv = [command, *valid_argv, flag, value]
            if multi and flag == "--inlet":
                argv = [command, *valid_argv, flag, value, value, value]
            if flag == "--voxel-size":
                argv = [command, *valid_argv, flag, value]
            bld.add(command, "number", f"{flag} {value}", argv, expect, names=flag.lstrip("-").split("-")[0])


def file_corruptions(bld, name, text_bytes):
    """The usual damage to any file: empty, truncated, garbage, NUL bytes, a UTF-16 copy."""
    ext = "".join(Path(name).suffixes)
    stem = Path(name).name[: -len(ext)] if ext else Path(name).name
    n = len(text_bytes)
    return [
        ("empty", bld.f(f"{stem}_empty{ext}", b"")),
        ("truncated to half", bld.f(f"{stem}_half{ext}", text_bytes[: n // 2])),
        # (a file of 20 bytes or fewer is whole at 20 bytes: no case)
        *([("truncated to 20 bytes", bld.f(f"{stem}_head{ext}", text_bytes[:20]))] if n > 20 else []),
        ("random bytes", bld.f(f"{stem}_garbage{ext}", garbage(2048))),
        ("NUL bytes inside", bld.f(f"{stem}_nul{ext}", text_bytes[: n // 3] + b"\0" * 64 + text_bytes[n // 3 :])),
    ]


def path_cases(bld, command, argv_with, slot, expect_names=True):
    """A path option given a folder, a missing file, a symlink loop and a name with traversal."""
    loop = bld.dir / "files" / f"loop_{command}_{slot}"
    loop.parent.mkdir(parents=True, exist_ok=True)
    if not loop.is_symlink():
        os.symlink(loop.name, loop)
    folder = bld.dir / "files" / "a_folder"
    folder.mkdir(parents=True, exist_ok=True)
    for what, p in [("folder as file", folder), ("missing file", bld.dir / "files" / "no_such_file.toml"),
                    ("symlink loop", loop), ("traversal to nowhere", bld.dir / "files/../../nope/x.json")]:
        bld.add(command, "path", f"{slot}: {what}", argv_with(str(p)), "refuse", names=Path(p).name)


def output_cases(bld, command, argv_with, is_folder, suffix=""):
    """Outputs that cannot be written: under a file, under /proc, onto an existing folder or file."""
    a_file = bld.f("plain_file.txt", b"x\n")
    folder = bld.dir / "files" / ("a_folder" + suffix)
    folder.mkdir(parents=True, exist_ok=True)
    targets = [("output under a regular file", a_file + "/out" + suffix),
               ("output in /proc (unwritable)", "/proc/hepaflow_sweep/out" + suffix),
               ("output is an existing file" if is_folder else "output is an existing folder",
                a_file if is_folder else str(folder))]
    for what, p in targets:
        bld.add(command, "path", what, argv_with(p), "refuse", names=None)


def surface_geometry_variants(verts, faces):
    """Degenerate and corrupt geometry derived from a valid closed vessel surface."""
    v, f = verts, faces
    c = [sum(p[i] for p in v) / len(v) for i in range(3)]
    scaled = lambda s: [tuple(c[i] + (p[i] - c[i]) * s for i in range(3)) for p in v]
    nan_v = list(v)
    nan_v[0] = (float("nan"), nan_v[0][1], nan_v[0][2])
    inf_v = list(v)
    inf_v[1] = (float("inf"), inf_v[1][1], inf_v[1][2])
    fin = [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (0.0, 10.0, 0.0), (3.0, 3.0, 0.0)]  # four points in one plane
    nonmanifold = list(f) + [[f[0][0], f[0][1], len(v)]], v + [tuple(x + 5 for x in v[f[0][2]])]
    return [
        ("coordinates x1e30", scaled(1e30), f, "refuse"),
        ("coordinates x1e6 (huge)", scaled(1e6), f, "warn"),
        ("coordinates x1e-9 (sub-micron)", scaled(1e-9), f, "refuse"),
        ("a NaN coordinate", nan_v, f, "refuse"),
        ("an infinite coordinate", inf_v, f, "refuse"),
        ("one triangle", v, f[:1], "refuse"),
        ("no triangles", v, [], "refuse"),
        ("all points coincide", [v[0]] * len(v), f, "refuse"),
        ("open: a tenth of the triangles removed", v, f[len(f) // 10 :], "warn"),
        ("non-manifold edge (three triangles)", nonmanifold[1], nonmanifold[0], "warn"),
        ("every triangle twice", v, f + f, "warn"),
        ("face index out of range", v, f[:-1] + [[0, 1, len(v) + 100]], "refuse"),
        ("flat tetrahedron fin", fin, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], "refuse"),
    ]


def build_cases(hepaflow, base, cases_dir, verts, faces):
    bld = Builder(base, cases_dir, verts, faces)
    B = bld.b
    ph_seed_pv = None
    for line in (base / "ph/truth/seeds.toml").read_text().splitlines():
        m = re.match(r"portal_vein = \[(.*)\]", line)
        if m:
            ph_seed_pv = m.group(1).replace(" ", "")

    # ---- controls: the valid inputs run ----
    bld.add("segment", "control", "valid NIfTI", ["segment", "--input", B("vol.nii"), "--output", "o",
                                                  "--structure", "v=150:400", "--qc=false"], "accept")
    for ext in ("mha", "nrrd"):
        bld.add("segment", "control", f"valid {ext}", ["segment", "--input", B(f"vol.{ext}"), "--output", "o",
                                                       "--structure", "v=150:400", "--qc=false"], "accept")
    for name in ("surf.stl", "surf_ascii.stl", "surf.ply", "surf.obj", "surf.vtk", "surf.vtp"):
        bld.add("import", "control", f"valid {name}", ["import", B(name), "-o", "o.stl"], "accept")
    bld.add("centerlines", "control", "valid STL", ["centerlines", "--surface", B("surf.stl"), "--output", "c.vtp"], "accept")
    bld.add("graph", "control", "valid VTP", ["graph", "--centerlines", B("y.vtp"), "--output", "g.network.json"], "accept")
    solve_argv = ["--network", B("pv.network.json"), "--params", B("params.toml"), "--inflow", B("inflow.csv"),
                  "--pvd-frames", "0", "--vtp=false"]
    bld.add("solve", "control", "valid", ["solve", *solve_argv, "--output", "o"], "accept")
    bld.add("run", "control", "valid case", ["run", B("case.toml"), "--workspace", "ws"], "accept")
    for tool in ("olufsen", "svonedsolver", "openbf"):
        bld.add("convert", "control", f"valid {tool}", ["convert", "--from", tool, "--to", "hepaflow", "--input",
                                                        B(CONVERT_INPUT[tool]), "--output", "o"], "accept")

    # ---- volumes ----
    shape = (32, 32, 32)
    vox = phantom_voxels()
    raw = struct.pack("<%dh" % len(vox), *vox)
    nii = nifti(shape, vox)
    seg = lambda path, *extra: ["segment", "--input", path, "--output", "o", "--structure", "v=150:400", "--qc=false", *extra]
    volumes = [
        ("NIfTI truncated data (half)", "trunc.nii", nii[: 352 + len(raw) // 2], "refuse"),
        ("NIfTI header only", "hdr_only.nii", nii[:352], "refuse"),
        ("NIfTI 100 bytes", "short.nii", nii[:100], "refuse"),
        ("NIfTI broken magic", "magic.nii", nifti(shape, vox, magic=b"xxxx"), "refuse"),
        ("NIfTI zero pixdim", "pix0.nii", nifti(shape, vox, spacing=(0.0, 1.0, 1.0)), "refuse"),
        ("NIfTI NaN pixdim", "pixnan.nii", nifti(shape, vox, spacing=(float("nan"), 1.0, 1.0)), "refuse"),
        ("NIfTI negative pixdim", "pixneg.nii", nifti(shape, vox, spacing=(-1.0, 1.0, 1.0)), "warn"),
        ("NIfTI huge dims, tiny file", "huge.nii", nifti((30000, 30000, 30000), vox[:10]), "refuse"),
        ("NIfTI zero dim", "dim0.nii", nifti((0, 32, 32), []), "refuse"),
        ("NIfTI dim[0] = 9", "ndim9.nii", nifti(shape, vox, dims0=9), "refuse"),
        ("NIfTI unknown datatype", "dtype.nii", nifti(shape, vox, datatype=4)[:70] + struct.pack("<h", 999) + nii[72:], "refuse"),
        ("NIfTI NaN voxels (float)", "nanvox.nii", nifti(shape, phantom_voxels(nan_fraction=0.05), datatype=16), "refuse"),
        ("NIfTI all voxels background (empty mask)", "blank.nii", nifti(shape, [-100] * len(vox)), "refuse"),
        ("NIfTI one voxel", "one.nii", nifti((1, 1, 1), [200]), "refuse"),
        # A plain NIfTI named .nii.gz is valid data under a misleading name (ITK reads it): no fault.
        ("nii.gz that is not gzip", "notgz.nii.gz", nii, "warn"),
        ("nii.gz truncated gzip", "truncgz.nii.gz", gzip.compress(nii)[: len(gzip.compress(nii)) // 2], "refuse"),
        ("MHA truncated data (5000 voxels)", "trunc.mha", mha(shape, raw[:10000]), "refuse"),
        ("MHA zero spacing", "sp0.mha", mha(shape, raw, {"ElementSpacing": "0 1 1"}), "refuse"),
        ("MHA NaN spacing", "spnan.mha", mha(shape, raw, {"ElementSpacing": "nan 1 1"}), "refuse"),
        ("MHA non-orthogonal directions", "skew.mha", mha(shape, raw, {"TransformMatrix": "1 0 0 1 1 0 0 0 1"}), "refuse"),
        ("MHA singular directions", "sing.mha", mha(shape, raw, {"TransformMatrix": "0 0 0 0 0 0 0 0 0"}), "refuse"),
        ("MHA huge DimSize", "huge.mha", mha((40000, 40000, 40000), raw), "refuse"),
        ("MHA unknown ElementType", "etype.mha", mha(shape, raw, {"ElementType": "MET_BOGUS"}), "refuse"),
        ("MHA NDims 2", "ndim2.mha", mha(shape, raw, {"NDims": "2", "DimSize": "32 32"}), "refuse"),
        ("MHA missing ElementDataFile data", "nodata.mha", mha(shape, b""), "refuse"),
        ("MHA external data file missing", "ext.mhd", mha(shape, b"").replace(b"LOCAL", b"missing.raw"), "refuse"),
        ("NRRD truncated data", "trunc.nrrd", nrrd(shape, raw[:10000]), "refuse"),
        ("NRRD zero direction", "dir0.nrrd", nrrd(shape, raw, {"space directions": "(0,0,0) (0,1,0) (0,0,1)"}), "refuse"),
        ("NRRD non-orthogonal directions", "skew.nrrd", nrrd(shape, raw, {"space directions": "(1,0,0) (1,1,0) (0,0,1)"}), "refuse"),
        ("NRRD NaN direction", "dirnan.nrrd", nrrd(shape, raw, {"space directions": "(nan,0,0) (0,1,0) (0,0,1)"}), "refuse"),
        ("NRRD huge sizes", "huge.nrrd", nrrd((40000, 40000, 40000), raw), "refuse"),
        ("NRRD unknown type", "type.nrrd", nrrd(shape, raw, {"type": "quaternion"}), "refuse"),
        ("NRRD unknown encoding", "enc.nrrd", nrrd(shape, raw, {"encoding": "zip-bomb"}), "refuse"),
        # zlib reads data that is not gzip as it is: teem gets the right voxels under a wrong encoding.
        ("NRRD gzip encoding, raw data", "gz.nrrd", nrrd(shape, raw, {"encoding": "gzip"}), "warn"),
        ("NRRD missing sizes", "nosizes.nrrd", nrrd(shape, raw, drop=("sizes",)), "refuse"),
        ("NRRD 4 dimensions", "dim4.nrrd", nrrd(shape, raw, {"dimension": "4", "sizes": "32 32 32 1"}), "refuse"),
    ]
    for what, name, data, expect in volumes:
        p = bld.f(name, data)
        bld.add("segment", "corrupt", what, seg(p), expect, names=name)
    for what, p in file_corruptions(bld, "volc.nii", nii) + file_corruptions(bld, "volc.nrrd", nrrd(shape, raw)):
        bld.add("segment", "corrupt", f"{Path(p).name}: {what}", seg(p), "refuse", names=Path(p).name)
    # label maps and options of the structures
    labels = nifti(shape, [1 if v == 200 else (2 if v == 100 else 0) for v in vox])
    lab = bld.f("labels.nii", labels)
    bad_specs = [
        ("--structure", "v=400:150", "window upside down", "refuse"),
        ("--structure", "v=nan:400", "NaN window", "refuse"),
        ("--structure", "v=150:400@1e300,0,0", "seed at 1e300 mm", "refuse"),
        ("--structure", "v=150:400@nan,0,0", "NaN seed", "refuse"),
        ("--structure", "v=150:400@1,2", "seed of two coordinates", "refuse"),
        ("--structure", "v=5000:6000", "window no voxel reaches (empty mask)", "refuse"),
        ("--structure", "v=", "empty spec", "refuse"),
        ("--structure", "../evil=150:400", "name with path traversal", "refuse"),
        ("--structure", "/tmp/evil=150:400", "absolute name", "refuse"),
        ("--structure", "v=150:400 --structure v=100:400", "the same name twice", "refuse"),
    ]
    for flag, spec, what, expect in bad_specs:
        parts = spec.split(" --structure ")
        argv = ["segment", "--input", B("vol.nii"), "--output", "o", "--qc=false"]
        for p in parts:
            argv += [flag, p]
        bld.add("segment", "degenerate" if "empty" in what else "number", what, argv, expect, names=None)
    for what, extra, expect in [
        ("label absent from the map", ["--labels", "v=7"], "refuse"),
        ("label 1e300", ["--labels", "v=1e300"], "refuse"),
        ("label NaN", ["--labels", "v=nan"], "refuse"),
        ("--roi inverted", ["--labels", "v=1", "--roi", "v=10,10,10:0,0,0"], "refuse"),
        ("--roi NaN", ["--labels", "v=1", "--roi", "v=nan,0,0:10,10,10"], "refuse"),
        ("--roi of an unknown structure", ["--labels", "v=1", "--roi", "w=0,0,0:10,10,10"], "refuse"),
        ("--cut zero normal", ["--labels", "v=1", "--cut", "v=0,0,0:0,0,0"], "refuse"),
        ("--cut NaN normal", ["--labels", "v=1", "--cut", "v=0,0,0:nan,0,1"], "refuse"),
        ("--from 2 with one input", ["--labels", "v=1", "--from", "v=2"], "refuse"),
        ("--from 0", ["--labels", "v=1", "--from", "v=0"], "refuse"),
        ("--clip to an unknown tissue", ["--labels", "v=1", "--clip", "v=liver:10"], "refuse"),
        ("--clip margin NaN", ["--labels", "v=1", "--labels", "l=2", "--clip", "v=l:nan"], "refuse"),
        ("--clip margin -5", ["--labels", "v=1", "--labels", "l=2", "--clip", "v=l:-5"], "refuse"),
        ("--tissue unknown structure", ["--labels", "v=1", "--tissue", "nothing"], "refuse"),
        ("--half-maximum unknown structure", ["--labels", "v=1", "--half-maximum", "w"], "refuse"),
        ("--segment on a plain label map", ["--segment", "v=Portal vein"], "refuse"),
        ("no structure", [], "refuse"),
    ]:
        bld.add("segment", "number" if "NaN" in what or "1e300" in what or "-5" in what else "degenerate", what,
                ["segment", "--input", lab, "--output", "o", "--qc=false", *extra], expect, names=None)
    option_cases(bld, hepaflow, "segment", ["--input", B("vol.nii"), "--output", "o", "--structure", "v=150:400",
                                            "--qc=false"], skip={"--qc-window-lo", "--qc-window-hi"})
    path_cases(bld, "segment", lambda p: seg(p), "--input")
    output_cases(bld, "segment", lambda p: ["segment", "--input", B("vol.nii"), "--output", p, "--structure",
                                            "v=150:400", "--qc=false"], True)

    # ---- surfaces: import and centerlines ----
    for what, v, f, expect in surface_geometry_variants(verts, faces):
        for kind in ("stl", "ply", "obj", "vtk", "vtp"):
            if kind != "stl" and ("x1e" in what or "twice" in what or "coincide" in what):
                continue  # the geometry, not the format, decides these: once is enough
            if kind == "stl" and "out of range" in what:
                continue  # a binary STL has no indices
            name = f"geo_{re.sub(r'[^a-z0-9]+', '_', what.lower())[:28]}{SURFACE_EXT[kind]}"
            p = bld.f(f"{kind}/{name}", surface_bytes(kind, v, f))
            bld.add("import", "degenerate", f"{kind}: {what}", ["import", p, "-o", "o.stl"], expect, names=name)
            if kind == "stl":
                e = "refuse" if expect == "refuse" else "warn"
                bld.add("centerlines", "degenerate", f"stl: {what}", ["centerlines", "--surface", p, "--output",
                                                                        "c.vtp"], e, names=name)
    ply_lie = bld.f("lie.ply", surface_bytes("ply", verts, faces, declared_vertices=len(verts) + 500))
    vtk_lie = bld.f("lie.vtk", surface_bytes("vtk", verts, faces, declared_vertices=len(verts) + 500))
    vtp_lie = bld.f("lie.vtp", surface_bytes("vtp", verts, faces, declared_vertices=len(verts) + 500))
    for p in (ply_lie, vtk_lie, vtp_lie):
        bld.add("import", "corrupt", f"{Path(p).name}: declares 500 more points than it holds", ["import", p, "-o", "o.stl"],
                "refuse", names=Path(p).name)
    for name in ("surf.stl", "surf_ascii.stl", "surf.ply", "surf.obj", "surf.vtk", "surf.vtp"):
        data = (base / name).read_bytes()
        for what, p in file_corruptions(bld, "c_" + name, data):
            bld.add("import", "corrupt", f"{Path(p).name}: {what}", ["import", p, "-o", "o.stl"], "refuse",
                    names=Path(p).name)
            if name in ("surf.stl", "surf.vtp"):
                bld.add("centerlines", "corrupt", f"{Path(p).name}: {what}", ["centerlines", "--surface", p, "--output",
                                                                              "c.vtp"], "refuse", names=Path(p).name)
    bld.add("import", "corrupt", "unknown extension .xyz", ["import", bld.f("s.xyz", b"1 2 3\n"), "-o", "o.stl"], "refuse",
            names="s.xyz")
    bld.add("import", "path", "output extension .txt", ["import", B("surf.stl"), "-o", "o.txt"], "refuse", names="o.txt")
    option_cases(bld, hepaflow, "import", [B("surf.stl"), "-o", "o.stl"])
    path_cases(bld, "import", lambda p: ["import", p, "-o", "o.stl"], "surface")
    output_cases(bld, "import", lambda p: ["import", B("surf.stl"), "-o", p], False, ".stl")
    cl = ["--surface", B("surf.stl"), "--output", "c.vtp"]
    option_cases(bld, hepaflow, "centerlines", cl, skip={"--inlet"})
    for what, extra, expect in [
        ("--inlet NaN", ["--inlet", "nan", "0", "0"], "refuse"),
        ("--inlet two values", ["--inlet", "1", "2"], "refuse"),
        ("--inlet 1 m away", ["--inlet", "1000", "1000", "1000"], "refuse"),
        ("--outlets empty file", ["--outlets", bld.f("outlets_empty.csv", b"")], "refuse"),
        ("--outlets header only", ["--outlets", B("outlets.csv")], "refuse"),
        ("--outlets NaN", ["--outlets", bld.f("outlets_nan.csv", b"x_mm,y_mm,z_mm\nnan,0,0\n")], "refuse"),
        ("--outlets wrong columns", ["--outlets", bld.f("outlets_cols.csv", b"a,b\n1,2\n")], "refuse"),
        ("--outlets far away", ["--outlets", bld.f("outlets_far.csv", b"x_mm,y_mm,z_mm\n1e6,0,0\n")], "refuse"),
        ("--outlets a folder", ["--outlets", str(bld.dir / "files")], "refuse"),
    ]:
        bld.add("centerlines", "number" if "NaN" in what else "degenerate", what, ["centerlines", *cl, *extra], expect,
                names=(extra[1].split("/")[-1] if extra[0] == "--outlets" else "inlet"))
    path_cases(bld, "centerlines", lambda p: ["centerlines", "--surface", p, "--output", "c.vtp"], "--surface")
    output_cases(bld, "centerlines", lambda p: ["centerlines", "--surface", B("surf.stl"), "--output", p], False, ".vtp")

    # ---- centerlines -> graph ----
    y = y_centerlines()
    cvar = [
        ("no radius array", centerlines_vtp(y, radius_name=None), "refuse"),
        ("radius array under another name", centerlines_vtp(y, radius_name="Radius"), "refuse"),
        ("a NaN radius", centerlines_vtp([[p if i != 10 else (*p[:3], float("nan")) for i, p in enumerate(l)] for l in y]), "refuse"),
        ("negative radii", centerlines_vtp([[(*p[:3], -p[3]) for p in l] for l in y]), "refuse"),
        ("zero radii", centerlines_vtp([[(*p[:3], 0.0) for p in l] for l in y]), "refuse"),
        ("a NaN point", centerlines_vtp([[p if i != 5 else (float("nan"), *p[1:]) for i, p in enumerate(l)] for l in y]), "refuse"),
        ("coordinates x1e30", centerlines_vtp(y_centerlines(1e30)), "refuse"),
        ("coordinates x1e6", centerlines_vtp(y_centerlines(1e6)), "warn"),
        ("no lines", centerlines_vtp([]), "refuse"),
        ("single-point lines", centerlines_vtp([l[:1] for l in y]), "refuse"),
        ("one line twice", centerlines_vtp([y[0], y[0]]), "warn"),
        ("lines that do not share an inlet", centerlines_vtp([y[0], [(p[0] + 100, *p[1:]) for p in y[1]]]), "refuse"),
        ("all points at one place", centerlines_vtp([[(0.0, 0.0, 0.0, 1.0)] * 20 for _ in y]), "refuse"),
        ("no SPACE field (frame unknown)", centerlines_vtp(y, space=None), "warn"),
        ("SPACE = RAS", centerlines_vtp(y, space="RAS"), "warn"),
        ("10000 lines", centerlines_vtp([y[0][:40] + [(0.001 * k, 1.0, 20 + 0.01 * j, 0.5) for j in range(3)] for k in range(10000)]), "warn"),
    ]
    for what, data, expect in cvar:
        name = "cl_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".vtp"
        p = bld.f(name, data)
        bld.add("graph", "degenerate", what, ["graph", "--centerlines", p, "--output", "g.network.json"], expect, names=name)
    for what, p in file_corruptions(bld, "clc.vtp", (base / "y.vtp").read_bytes()):
        bld.add("graph", "corrupt", f"{Path(p).name}: {what}", ["graph", "--centerlines", p, "--output", "g.network.json"],
                "refuse", names=Path(p).name)
    option_cases(bld, hepaflow, "graph", ["--centerlines", B("y.vtp"), "--output", "g.network.json"])
    path_cases(bld, "graph", lambda p: ["graph", "--centerlines", p, "--output", "g.network.json"], "--centerlines")
    output_cases(bld, "graph", lambda p: ["graph", "--centerlines", B("y.vtp"), "--output", p], False, ".network.json")
    bld.add("graph", "path", "--name with traversal", ["graph", "--centerlines", B("y.vtp"), "--output", "g.network.json",
                                                       "--name", "../../evil"], "warn", names="name")

    # ---- network JSON: check and solve ----
    net = json.loads((base / "pv.network.json").read_text())
    text = (base / "pv.network.json").read_text()

    def net_variant(fn):
        d = json.loads(json.dumps(net))
        fn(d)
        return json.dumps(d, indent=1)

    def setv(idx, key, val):
        return lambda d: d["vessels"][idx].__setitem__(key, val)

    def chain(n):
        vs = []
        for i in range(n):
            vs.append({"id": i, "parent": i - 1 if i else None, "children": [i + 1] if i + 1 < n else [],
                       "length": 1.0, "radius_in": 1.0, "radius_out": 1.0, "radius_sd": 0.0,
                       "points": [[0, 0, i, 1.0], [0, 0, i + 1, 1.0]]})
        return {**{k: v for k, v in net.items() if k != "vessels"}, "vessels": vs}

    def star(n):
        vs = [{"id": 0, "parent": None, "children": list(range(1, n + 1)), "length": 10.0, "radius_in": 5.0,
               "radius_out": 5.0, "radius_sd": 0.0, "points": [[0, 0, 0, 5.0], [0, 0, 10, 5.0]]}]
        for i in range(1, n + 1):
            vs.append({"id": i, "parent": 0, "children": [], "length": 5.0, "radius_in": 0.5, "radius_out": 0.5,
                       "radius_sd": 0.0, "points": [[0, 0, 10, 0.5], [0, 1, 15, 0.5]]})
        return {**{k: v for k, v in net.items() if k != "vessels"}, "vessels": vs}

    last = len(net["vessels"]) - 1
    networks = [
        ("length 1e400", mutate_text(text, '"length": ', '"length": 1e400, "x_": '), "refuse"),
        ("length NaN (literal)", mutate_text(text, '"length": ', '"length": NaN, "x_": '), "refuse"),
        ("length 0", net_variant(setv(1, "length", 0)), "refuse"),
        ("length -3", net_variant(setv(1, "length", -3)), "refuse"),
        ("length 1e300 mm", net_variant(setv(1, "length", 1e300)), "refuse"),
        ("length a string", net_variant(setv(1, "length", "5")), "refuse"),
        ("radius_in 0", net_variant(setv(1, "radius_in", 0)), "refuse"),
        ("radius_out -1", net_variant(setv(1, "radius_out", -1)), "refuse"),
        ("radius_in 1e300", net_variant(setv(1, "radius_in", 1e300)), "refuse"),
        ("radius_sd -1", net_variant(setv(1, "radius_sd", -1)), "refuse"),
        ("radius null", net_variant(setv(1, "radius_in", None)), "refuse"),
        ("id 3.5", net_variant(setv(1, "id", 3.5)), "refuse"),
        ("id -1", net_variant(setv(1, "id", -1)), "refuse"),
        ("id duplicated", net_variant(lambda d: d["vessels"][2].__setitem__("id", d["vessels"][1]["id"])), "refuse"),
        ("parent is itself", net_variant(lambda d: d["vessels"][1].__setitem__("parent", d["vessels"][1]["id"])), "refuse"),
        ("parent missing vessel", net_variant(setv(1, "parent", 9999)), "refuse"),
        ("cycle: root has a parent", net_variant(lambda d: d["vessels"][0].__setitem__("parent", d["vessels"][last]["id"])), "refuse"),
        ("child list disagrees", net_variant(lambda d: d["vessels"][0].__setitem__("children", [])), "refuse"),
        ("two roots", net_variant(setv(1, "parent", None)), "refuse"),
        ("no vessels", net_variant(lambda d: d.__setitem__("vessels", [])), "refuse"),
        ("vessels an object", net_variant(lambda d: d.__setitem__("vessels", {})), "refuse"),
        ("no vessels key", net_variant(lambda d: d.pop("vessels")), "refuse"),
        ("format other", net_variant(lambda d: d.__setitem__("format", "other")), "refuse"),
        ("version 99", net_variant(lambda d: d.__setitem__("version", 99)), "refuse"),
        ('"name": 5', net_variant(lambda d: d.__setitem__("name", 5)), "refuse"),
        ("length_unit furlong", net_variant(lambda d: d.__setitem__("length_unit", "furlong")), "refuse"),
        ("frame XYZ", net_variant(lambda d: d.__setitem__("frame", "XYZ")), "refuse"),
        ("a NaN point (null)", net_variant(lambda d: d["vessels"][1]["points"][0].__setitem__(0, None)), "refuse"),
        ("point of 2 values", net_variant(lambda d: d["vessels"][1]["points"].__setitem__(0, [1, 2])), "refuse"),
        ("points disagree with length (x1000)", net_variant(setv(1, "length", net["vessels"][1]["length"] * 1000)), "warn"),
        ("200000-deep nesting", '{"vessels": ' + "[" * 200000 + "]" * 200000 + "}", "refuse"),
        # Valid trees: `check` states what their run would hold (2 and 5.7 GB at the default grid) and
        # warns past numerics.max_memory_mb; `solve` refuses the chain's 3800 mmHg steady state.
        ("10000-vessel chain", json.dumps(chain(10000)), "warn"),
        ("10000-outlet star", json.dumps(star(10000)), "warn"),
        ("trailing garbage", text + "\n}}}", "refuse"),
        ("a top-level array", "[1, 2, 3]", "refuse"),
    ]
    for what, data, expect in networks:
        name = "net_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".network.json"
        p = bld.f(name, data)
        bld.add("check", "degenerate" if expect != "refuse" or "vessel" in what else "corrupt", what, ["check", p], expect,
                names=name)
        if what not in ("a top-level array", "trailing garbage", "no vessels key"):
            bld.add("solve", "degenerate" if "vessel" in what or "cycle" in what else "corrupt", what,
                    ["solve", *solve_argv[2:], "--network", p, "--output", "o"], expect, names=name)
    for what, p in file_corruptions(bld, "netc.network.json", text.encode()):
        bld.add("check", "corrupt", f"{Path(p).name}: {what}", ["check", p], "refuse", names=Path(p).name)

    # ---- parameter TOML: every numeric key ----
    params = (base / "params.toml").read_text()
    keys = {"blood": ["density_g_per_cm3", "viscosity_g_per_cm_s"],
            "wall": ["k1_g_per_cm_s2", "k2_per_cm", "k3_g_per_cm_s2", "p0_mmHg"],
            "flow": ["period_s"],
            "outlet": ["alpha", "beta", "lrr", "r_min_cm", "ks1_g_per_cm_s2", "ks2_per_cm", "ks3_g_per_cm_s2"],
            "numerics": ["cfl", "periodicity_tolerance", "max_periods", "points_per_cm", "min_points",
                         "storage_tolerance", "min_periods", "junction_tolerance", "junction_max_iterations",
                         "max_taper_per_interval"]}
    negative_ok = {"k2_per_cm", "ks2_per_cm", "p0_mmHg", "ks1_g_per_cm_s2", "ks3_g_per_cm_s2"}
    for section, names in keys.items():
        for key in names:
            for value, expect in [("nan", "refuse"), ("-1.0", "warn" if key in negative_ok else "refuse"),
                                  ("1e300", "warn" if key in negative_ok or "tolerance" in key else "refuse")]:
                lines = params.splitlines()
                start = lines.index(f"[{section}]") if f"[{section}]" in lines else None
                if start is None:
                    lines.append(f"[{section}]")
                    start = len(lines) - 1
                body = [i for i in range(start + 1, len(lines)) if re.match(rf"{key}\s*=", lines[i])]
                new = f"{key} = {value}"
                if key == "points_per_cm":
                    new += '\ngrid = "points_per_cm"'
                if body:
                    lines[body[0]] = new
                else:
                    lines.insert(start + 1, new)
                name = f"p_{key}_{value.replace('.', '_').replace('-', 'm')}.toml"
                p = bld.f(name, "\n".join(lines) + "\n")
                bld.add("solve", "number", f"[{section}] {key} = {value}", ["solve", *solve_argv[:2], "--params", p,
                        *solve_argv[4:], "--output", "o"], expect, names=name)
    for what, data in [
        ("empty parameter file", ""),
        ("unknown section", params + "\n[bogus]\nx = 1\n"),
        ("unknown key", params.replace("[blood]", "[blood]\ndensty = 1.0")),
        ("law unknown", params.replace('law = "olufsen"', 'law = "rubber"')),
        ("a string where a number goes", params.replace("cfl = 0.5", 'cfl = "half"')),
        ("r_min_cm >= terminal radius", params.replace("r_min_cm = 0.01", "r_min_cm = 0.5")),  # warned (issue 16)
        ("unstable: cfl 1.5", params.replace("cfl = 0.5", "cfl = 1.5")),
        ("min_periods > max_periods", params.replace("max_periods = 40", "max_periods = 1\nmin_periods = 5")),
        ("terminal override for a missing vessel", params + "\n[terminals.9999]\nr_min_cm = 0.02\n"),
        ("vessel override for a missing vessel", params + "\n[vessels.9999]\nk3_g_per_cm_s2 = 1e5\n"),
        ("vessel id 1.5", params + "\n[vessels.1.5]\nk3_g_per_cm_s2 = 1e5\n"),
        ("TOML syntax error", params.replace("[wall]", "[wall")),
        ("duplicate key", params.replace("cfl = 0.5", "cfl = 0.5\ncfl = 0.4")),
    ]:
        name = "par_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".toml"
        p = bld.f(name, data)
        # An empty file is a stated warning (issue 16: a user could mean every default).
        # r_min at or above a terminal's radius is a single-segment tree, which a real network's few
        # narrowest terminals may have: a stated warning, like the others here.
        expect = "warn" if what.startswith(("unstable", "empty", "r_min")) else "refuse"
        bld.add("solve", "degenerate", what, ["solve", *solve_argv[:2], "--params", p, *solve_argv[4:], "--output", "o"],
                expect, names=name)
        needs_network = "missing vessel" in what or "terminal radius" in what
        bld.add("check", "degenerate", what, ["check", "--kind", "params", p], "warn" if needs_network else expect,
                names=name)
    for what, p in file_corruptions(bld, "parc.toml", params.encode()):
        # Half a parameter file is a valid file with sections missing, each of which is warned about.
        bld.add("solve", "corrupt", f"{Path(p).name}: {what}", ["solve", *solve_argv[:2], "--params", p, *solve_argv[4:],
                "--output", "o"], "warn" if what == "truncated to half" else "refuse", names=Path(p).name)

    # ---- inflow CSV ----
    inflow = (base / "inflow.csv").read_text()
    rows = [l for l in inflow.splitlines() if l and not l.startswith("#")]
    header, data_rows = rows[0], rows[1:]
    T = 0.658
    inflows = [
        ("header only", header + "\n", "refuse"),
        ("one row", header + "\n" + data_rows[0] + "\n", "refuse"),
        ("a NaN flow", header + "\n" + "\n".join(data_rows[:5] + ["0.02,nan"] + data_rows[6:]) + "\n", "refuse"),
        ("an infinite flow", header + "\n" + "\n".join(data_rows[:5] + ["0.02,inf"] + data_rows[6:]) + "\n", "refuse"),
        ("times decreasing", header + "\n" + "\n".join(reversed(data_rows)) + "\n", "refuse"),
        ("a repeated time", header + "\n" + "\n".join(data_rows[:5] + [data_rows[5]] + data_rows[5:]) + "\n", "refuse"),
        ("not starting at 0", header + "\n" + "\n".join(data_rows[10:]) + "\n", "refuse"),
        # a long wrap to the first sample is a stated warning (a user could mean it)
        ("covering half the period", header + "\n" + "\n".join(data_rows[: len(data_rows) // 2]) + "\n", "warn"),
        ("times past the period (x10)", header + "\n" + "\n".join(
            f"{float(r.split(',')[0]) * 10},{r.split(',')[1]}" for r in data_rows) + "\n", "refuse"),
        ("times 1e300", header + "\n0,1\n1e300,2\n", "refuse"),
        ("flows 1e300", header + "\n" + "\n".join(f"{r.split(',')[0]},1e300" for r in data_rows) + "\n", "refuse"),
        ("missing column", "t_s\n" + "\n".join(r.split(",")[0] for r in data_rows) + "\n", "refuse"),
        ("wrong header", "time,flow\n" + "\n".join(data_rows) + "\n", "warn"),
        ("a text cell", header + "\n" + "\n".join(data_rows[:5] + ["0.02,abc"] + data_rows[6:]) + "\n", "refuse"),
        ("ragged row", header + "\n" + "\n".join(data_rows[:5] + ["0.02,1,2"] + data_rows[6:]) + "\n", "refuse"),
        ("all flows zero", header + "\n" + "\n".join(f"{r.split(',')[0]},0" for r in data_rows) + "\n", "refuse"),
        ("1 000 000 rows", header + "\n" + "\n".join(f"{T * i / 1e6:.9f},10" for i in range(1000000)) + "\n", "warn"),
    ]
    for what, data, expect in inflows:
        name = "in_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".csv"
        p = bld.f(name, data)
        bld.add("solve", "degenerate" if "row" in what or "zero" in what else "corrupt", what,
                ["solve", *solve_argv[:4], "--inflow", p, *solve_argv[6:], "--output", "o"], expect, names=name)
        bld.add("check", "degenerate" if "row" in what or "zero" in what else "corrupt", what,
                ["check", "--kind", "inflow", "--period-s", str(T), p], expect, names=name)
    for what, p in file_corruptions(bld, "inc.csv", inflow.encode()):
        bld.add("solve", "corrupt", f"{Path(p).name}: {what}", ["solve", *solve_argv[:4], "--inflow", p, *solve_argv[6:],
                "--output", "o"], "warn" if what == "truncated to half" else "refuse", names=Path(p).name)
    option_cases(bld, hepaflow, "solve", [*solve_argv, "--output", "o"])
    for slot, idx in (("--network", 1), ("--params", 3), ("--inflow", 5)):
        def argv_with(p, idx=idx):
            a = list(solve_argv)
            a[idx] = p
            return ["solve", *a, "--output", "o"]
        path_cases(bld, "solve", argv_with, slot)
    output_cases(bld, "solve", lambda p: ["solve", *solve_argv, "--output", p], True)

    # ---- perfuse and kl ----
    terms = (base / "solve/terminals.csv").read_text()
    trows = [l for l in terms.splitlines() if l and not l.startswith("#")]
    perf = lambda t, tissue=B("seg/tissue.ply"), *extra: ["perfuse", "--terminals", t, "--tissue", tissue, "--output",
                                                          "o", "--pictures=false", *extra]
    for what, data, expect in [
        ("header only", trows[0] + "\n", "refuse"),
        ("a NaN flow", "\n".join(trows[:2] + [re.sub(r",[^,]*,([^,]*)$", r",nan,\1", trows[2])] + trows[3:]) + "\n", "refuse"),
        ("NaN position of every outlet", trows[0] + "\n" + "\n".join(
            ",".join([r.split(",")[0], "nan", "nan", "nan"] + r.split(",")[4:]) for r in trows[1:]) + "\n", "refuse"),
        ("outlets 1 km away", trows[0] + "\n" + "\n".join(
            ",".join([r.split(",")[0], "1e6", "1e6", "1e6"] + r.split(",")[4:]) for r in trows[1:]) + "\n", "refuse"),
        ("negative flows", trows[0] + "\n" + "\n".join(
            ",".join(r.split(",")[:4] + ["-1"] + r.split(",")[5:]) for r in trows[1:]) + "\n", "warn"),
        ("all flows zero", trows[0] + "\n" + "\n".join(
            ",".join(r.split(",")[:4] + ["0"] + r.split(",")[5:]) for r in trows[1:]) + "\n", "refuse"),
        ("duplicated vessel ids", "\n".join(trows + trows[1:2]) + "\n", "refuse"),
        ("missing column", "\n".join(",".join(r.split(",")[:4]) for r in trows) + "\n", "refuse"),
    ]:
        name = "term_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".csv"
        p = bld.f(name, data)
        bld.add("perfuse", "degenerate", what, perf(p), expect, names=name)
    for what, p in file_corruptions(bld, "termc.csv", terms.encode()):
        bld.add("perfuse", "corrupt", f"{Path(p).name}: {what}", perf(p), "refuse", names=Path(p).name)
    tply = (base / "seg/tissue.ply").read_bytes()
    hdr_end = tply.index(b"end_header\n") + len(b"end_header\n")
    n_pts = (len(tply) - hdr_end) // 12
    for what, data, expect in [
        ("PLY declares more points than it holds", tply[:hdr_end].replace(b"vertex %d" % n_pts, b"vertex %d" % (n_pts + 1000)) + tply[hdr_end:], "refuse"),
        ("PLY truncated points", tply[: hdr_end + 12 * (n_pts // 2) + 5], "refuse"),
        ("PLY zero points", tply[:hdr_end].replace(b"vertex %d" % n_pts, b"vertex 0"), "refuse"),
        ("PLY NaN points", tply[:hdr_end] + struct.pack("<3f", *(3 * [float("nan")])) * n_pts, "refuse"),
        ("CSV tissue header only", b"x,y,z\n", "refuse"),
        ("CSV tissue one point", b"x,y,z\n0,0,0\n", "warn"),
        ("CSV tissue NaN", b"x,y,z\nnan,0,0\n1,1,1\n", "refuse"),
    ]:
        ext = ".csv" if what.startswith("CSV") else ".ply"
        name = "tis_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ext
        p = bld.f(name, data)
        bld.add("perfuse", "degenerate" if "zero" in what or "one" in what else "corrupt", what,
                perf(B("solve/terminals.csv"), p), expect, names=name)
    for what, p in file_corruptions(bld, "tisc.ply", tply[:4000]):
        bld.add("perfuse", "corrupt", f"{Path(p).name}: {what}", perf(B("solve/terminals.csv"), p), "refuse",
                names=Path(p).name)
    option_cases(bld, hepaflow, "perfuse", ["--terminals", B("solve/terminals.csv"), "--tissue", B("seg/tissue.ply"),
                                            "--output", "o"])
    path_cases(bld, "perfuse", lambda p: perf(B("solve/terminals.csv"), p), "--tissue")
    path_cases(bld, "perfuse", lambda p: perf(p), "--terminals")
    output_cases(bld, "perfuse", lambda p: ["perfuse", "--terminals", B("solve/terminals.csv"), "--tissue",
                                            B("seg/tissue.ply"), "--output", p, "--pictures=false"], True)
    bld.add("perfuse", "path", "NAME=PATH with traversal", perf("../../evil=" + B("solve/terminals.csv")), "refuse",
            names="evil")
    kl_dir = bld.dir / "files" / "kl"
    for name, damage in [("no_tissue", None), ("empty_tissue", b""), ("garbage_tissue", garbage(3000))]:
        d = kl_dir / name
        shutil.copytree(base / "p2", d, dirs_exist_ok=True)
        (d / "tissue.vtp").unlink()
        if damage is not None:
            write(d / "tissue.vtp", damage)
        bld.add("kl", "corrupt", f"case folder with {name.replace('_', ' ')}", ["kl", B("p1"), str(d), "--output", "k.csv"],
                "refuse", names=name)
    for what, extra, expect in [
        ("unknown quantity", ["--quantities", "bogus"], "refuse"),
        ("one case only", None, "refuse"),
        ("the same case twice", ["--reference", B("p1")], "warn"),
        ("bins 1e9", ["--bins", "1000000000"], "refuse"),
    ]:
        argv = ["kl", B("p1"), *([] if extra is None else [B("p2")]), "--output", "k.csv", *(extra or [])]
        bld.add("kl", "degenerate", what, argv, expect, names=None)
    option_cases(bld, hepaflow, "kl", [B("p1"), B("p2"), "--output", "k.csv"])
    path_cases(bld, "kl", lambda p: ["kl", B("p1"), p, "--output", "k.csv"], "case")
    output_cases(bld, "kl", lambda p: ["kl", B("p1"), B("p2"), "--output", p], False, ".csv")

    # ---- impedance ----
    option_cases(bld, hepaflow, "impedance", ["--harmonics", "4"], skip=())
    for what, extra, expect in [
        ("length 1e-300, ks2 1e6, period 1e9", ["--root-radius-cm", "1e-300", "--ks2-per-cm", "1e6", "--period-s", "1e9",
                                                "--impulse-response", "z.csv"], "refuse"),
        ("--ks2 1e6", ["--ks2-per-cm", "1e6"], "refuse"),
        ("r_min >= root radius", ["--r-min-cm", "0.2"], "warn"),
        ("alpha 1 (endless tree)", ["--alpha", "1"], "refuse"),
        ("alpha+beta tiny (one segment)", ["--alpha", "1e-9", "--beta", "1e-9"], "warn"),
        ("--harmonics 1e9", ["--harmonics", "1000000000"], "refuse"),
        ("--samples 0", ["--impulse-response", "z.csv", "--samples", "0"], "refuse"),
    ]:
        bld.add("impedance", "number", what, ["impedance", *extra], expect, names=None)
    output_cases(bld, "impedance", lambda p: ["impedance", "--harmonics", "4", "--output", p], False, ".csv")
    output_cases(bld, "impedance", lambda p: ["impedance", "--harmonics", "4", "--impulse-response", p], False, ".csv")

    # ---- calibrate: targets; sensitivity: ranges ----
    cal = ["--network", B("pv.network.json"), "--params", B("params.toml"), "--inflow", B("inflow.csv"),
           "--max-evaluations", "3"]
    targets = (base / "targets.toml").read_text()
    for what, data, expect in [
        ("empty targets file", "", "refuse"),
        ("no [[free]]", targets.split("[[free]]")[0], "refuse"),
        ("no [[target]]", "[[free]]" + targets.split("[[free]]")[1], "refuse"),
        ("vessel not in the network", targets.replace("vessel = 0", "vessel = 9999"), "refuse"),
        ("vessel 0.5", targets.replace("vessel = 0", "vessel = 0.5"), "refuse"),
        ("unknown quantity", targets.replace("p_mean_mmHg", "p_bogus"), "refuse"),
        ("unknown location", targets.replace('"mid"', '"middle-ish"'), "refuse"),
        ("sd 0", targets.replace("sd = 0.5", "sd = 0"), "refuse"),
        ("sd NaN", targets.replace("sd = 0.5", "sd = nan"), "refuse"),
        ("value NaN", targets.replace("value = 9.0", "value = nan"), "refuse"),
        ("value 1e300", targets.replace("value = 9.0", "value = 1e300"), "refuse"),
        ("unknown free key", targets.replace("outlet.lrr", "outlet.bogus"), "refuse"),
        ("non-numeric free key", targets.replace("outlet.lrr", "wall.law"), "refuse"),
        ("min > max", targets.replace("min = 20", "min = 90"), "refuse"),
        ("log scale with min 0", targets.replace("min = 20", "min = 0"), "refuse"),
        ("min NaN", targets.replace("min = 20", "min = nan"), "refuse"),
        ("max inf", targets.replace("max = 80", "max = inf"), "refuse"),
        ("unknown scale", targets.replace('"log"', '"cubic"'), "refuse"),
    ]:
        name = "tg_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".toml"
        p = bld.f(name, data)
        bld.add("calibrate", "number" if "NaN" in what or "1e300" in what or "inf" in what else "degenerate", what,
                ["calibrate", *cal, "--targets", p, "--output", "o"], expect, names=name)
        needs_network = "network" in what or "1e300" in what  # only a solve can tell
        bld.add("check", "number" if "NaN" in what else "degenerate", what, ["check", "--kind", "targets", p],
                "warn" if needs_network else expect, names=name)
    option_cases(bld, hepaflow, "calibrate", [*cal, "--targets", B("targets.toml"), "--output", "o"],
                 skip={"--max-evaluations"})
    bld.add("calibrate", "number", "--max-evaluations 0", ["calibrate", *cal[:-2], "--max-evaluations", "0", "--targets",
            B("targets.toml"), "--output", "o"], "refuse", names="max-evaluations")
    path_cases(bld, "calibrate", lambda p: ["calibrate", *cal, "--targets", p, "--output", "o"], "--targets")
    output_cases(bld, "calibrate", lambda p: ["calibrate", *cal, "--targets", B("targets.toml"), "--output", p], True)
    sen = ["--network", B("pv.network.json"), "--params", B("params.toml"), "--inflow", B("inflow.csv"), "--method",
           "morris", "--samples", "2", "--threads", "1"]
    ranges = (base / "ranges.toml").read_text()
    for what, data, expect in [
        ("empty ranges file", "", "refuse"),
        ("unknown key", ranges.replace("outlet.lrr", "outlet.bogus"), "refuse"),
        ("min > max", ranges.replace("min = 40", "min = 70"), "refuse"),
        ("min = max", ranges.replace("min = 40", "min = 60"), "refuse"),
        ("min NaN", ranges.replace("min = 40", "min = nan"), "refuse"),
        ("max 1e300", ranges.replace("max = 60", "max = 1e300"), "refuse"),
        ("log scale, negative min", ranges.replace("min = 40", "min = -1"), "refuse"),
        ("the same key twice", ranges + "\n" + ranges, "refuse"),
        ("output vessel missing", ranges + '\n[[output]]\nvessel = 9999\nlocation = "mid"\nquantity = "p_mean_mmHg"\n', "refuse"),
        ("output quantity unknown", ranges + '\n[[output]]\nvessel = 0\nlocation = "mid"\nquantity = "bogus"\n', "refuse"),
    ]:
        name = "rg_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".toml"
        p = bld.f(name, data)
        bld.add("sensitivity", "number" if "NaN" in what or "1e300" in what else "degenerate", what,
                ["sensitivity", *sen, "--ranges", p, "--output", "o"], expect, names=name)
    option_cases(bld, hepaflow, "sensitivity", [*sen, "--ranges", B("ranges.toml"), "--output", "o"],
                 skip={"--samples", "--threads"})
    for what, extra in [("--samples 0", ["--samples", "0"]), ("--samples 1e9", ["--samples", "1000000000"]),
                        ("--levels 3 (odd)", ["--levels", "3"]), ("--threads -1", ["--threads", "-1"])]:
        bld.add("sensitivity", "number", what, ["sensitivity", *sen, "--ranges", B("ranges.toml"), "--output", "o",
                                                *extra], "refuse", names=extra[0].lstrip("-"))
    path_cases(bld, "sensitivity", lambda p: ["sensitivity", *sen, "--ranges", p, "--output", "o"], "--ranges")

    # ---- convert: Olufsen, svOneDSolver, openBF ----
    for tool in ("olufsen", "svonedsolver", "openbf"):
        folder = base / tool
        for f in sorted(folder.iterdir()):
            if not f.is_file() or f.suffix in (".json", ".md") or f.name.startswith("README"):
                continue  # not read by convert
            text_b = f.read_bytes()
            variants = file_corruptions(bld, f"{tool}_{f.name}", text_b)
            # numbers: the first number of the file's body (not of a '#' comment line) made NaN and 1e300
            for token, label in ((b"nan", "a NaN number"), (b"1e300", "a number 1e300"), (b"-1", "a number -1")):
                m = next((m for m in re.finditer(rb"(?<![\w.])\d+\.\d+(?:[eE][-+]?\d+)?", text_b)
                          if not text_b[text_b.rfind(b"\n", 0, m.start()) + 1 :].lstrip().startswith(b"#")), None)
                if m:
                    variants.append((label, bld.f(f"{tool}_{label.split()[-1]}_{f.name}",
                                                  text_b[: m.start()] + token + text_b[m.end() :])))
            for what, p in variants:
                d = bld.dir / "files" / f"conv_{tool}_{f.name}_{re.sub(r'[^a-z0-9]+', '_', what)}"
                shutil.copytree(folder, d, dirs_exist_ok=True)
                shutil.copy(p, d / f.name)
                given = d if tool == "olufsen" else d / Path(CONVERT_INPUT[tool]).name
                bld.add("convert", "corrupt" if "number" not in what else "number", f"{tool} {f.name}: {what}",
                        ["convert", "--from", tool, "--to", "hepaflow", "--input", str(given), "--output", "o"],
                        # openBF half a file: the vessels before the cut, a valid tree whose open ends
                        # are warned about (format_openbf.cpp).
                        "warn" if "-1" in what or (tool == "openbf" and what == "truncated to half") else "refuse",
                        names=f.name)
    for what, extra in [("unknown --from", ["--from", "bogus", "--to", "hepaflow", "--input", B("hf")]),
                        ("unknown --to", ["--from", "hepaflow", "--to", "bogus", "--input", B("hf")]),
                        ("input missing", ["--from", "olufsen", "--to", "hepaflow", "--input", "nowhere"]),
                        ("olufsen input is a file", ["--from", "olufsen", "--to", "hepaflow", "--input", B("params.toml")])]:
        bld.add("convert", "path", what, ["convert", *extra, "--output", "o"], "refuse", names=None)
    bld.add("convert", "path", "openbf input is a folder", ["convert", "--from", "openbf", "--to", "hepaflow", "--input",
                                                           B("openbf"), "--output", "o"], "refuse", names="openbf")
    bld.add("convert", "path", "svonedsolver input is a folder", ["convert", "--from", "svonedsolver", "--to", "hepaflow",
                                                                 "--input", B("svonedsolver"), "--output", "o"], "refuse",
            names="svonedsolver")
    output_cases(bld, "convert", lambda p: ["convert", "--from", "hepaflow", "--to", "olufsen", "--input", B("hf"),
                                            "--output", p], True)

    # ---- check: case files ----
    case = (base / "case.toml").read_text()
    for what, data, expect in [
        ("unknown top-level section", case + "\n[bogus]\n", "refuse"),
        ("scenario named ../../x", case.replace('name = "a"', 'name = "../../x"'), "refuse"),
        ("scenario named /tmp/x", case.replace('name = "a"', 'name = "/tmp/hepaflow_sweep_abs"'), "refuse"),
        ("network named ../up", case.replace("portal_vein", "../up"), "refuse"),
        ("scenario period_s NaN", case.replace('inflow = "inflow.csv" }', 'inflow = "inflow.csv", period_s = nan }'), "refuse"),
        ("scenario height_cm 1e300", case.replace('name = "a"', 'name = "a"\nheight_cm = 1e300\nweight_kg = 60'), "refuse"),
        ("scenario params missing", case.replace('params = "params.toml"', 'params = "missing.toml"'), "refuse"),
        ("scenario params a folder", case.replace('params = "params.toml"', 'params = "hf"'), "refuse"),
        ("two entry points", case.replace("[input]", '[input]\nct = "ph/ct.nii.gz"'), "refuse"),
        ("no scenario", case.split("[[scenario]]")[0], "warn"),
        ("duplicate scenario names", case + '\n[[scenario]]\nname = "a"\nportal_vein = { params = "params.toml", inflow = "inflow.csv" }\n', "refuse"),
        ("kl naming a missing scenario", case + '\n[[kl]]\na = "a"\nb = "zzz"\n', "refuse"),
        ("a key of the wrong type", case.replace('name = "sweep"', "name = 5"), "refuse"),
        ("empty case file", "", "refuse"),
    ]:
        name = "case_" + re.sub(r"[^a-z0-9]+", "_", what.lower())[:30] + ".toml"
        p = base / name  # beside the base inputs, so that the relative paths resolve
        write(p, data)
        bld.add("check", "path" if "named" in what else "degenerate", what, ["check", "--kind", "case", str(p)], expect,
                names=name)
        bld.add("run", "path" if "named" in what else "degenerate", what, ["run", str(p), "--workspace", "ws"], expect,
                names=name)
    ws_file = bld.f("ws_is_a_file", b"x")
    ws_loop = bld.dir / "files" / "ws_loop"
    if not ws_loop.is_symlink():
        os.symlink("ws_loop", ws_loop)
    for what, ws in [("workspace is a file", ws_file), ("workspace is a symlink loop", str(ws_loop)),
                     ("workspace in /proc", "/proc/hepaflow_ws")]:
        bld.add("run", "path", what, ["run", B("case.toml"), "--workspace", ws], "refuse", names=Path(ws).name)
    path_cases(bld, "run", lambda p: ["run", p, "--workspace", "ws"], "case")
    path_cases(bld, "check", lambda p: ["check", p], "file")

    # ---- phantom ----
    option_cases(bld, hepaflow, "phantom", ["--output", "o", "--size", "0.4", "--voxel-size", "1.2",
                                            "--min-portal-vessels", "5", "--min-artery-vessels", "3"],
                 skip={"--size", "--voxel-size", "--min-portal-vessels", "--min-artery-vessels"})
    for what, extra, expect in [
        ("--size 0", ["--size", "0"], "refuse"), ("--size nan", ["--size", "nan"], "refuse"),
        ("--size 1e6", ["--size", "1e6"], "refuse"), ("--voxel-size 0", ["--voxel-size", "0"], "refuse"),
        ("--voxel-size 1e-4", ["--voxel-size", "1e-4"], "refuse"), ("--voxel-size nan", ["--voxel-size", "nan"], "refuse"),
        ("--voxel-size two values", ["--voxel-size", "1", "1"], "refuse"),
        ("--min-portal-vessels 1e9", ["--min-portal-vessels", "1000000000"], "refuse"),
        ("--min-portal-vessels -1", ["--min-portal-vessels", "-1"], "refuse"),
    ]:
        bld.add("phantom", "number", what, ["phantom", "--output", "o", *extra], expect,
                names=extra[0].lstrip("-").split("-")[0])
    output_cases(bld, "phantom", lambda p: ["phantom", "--output", p, "--size", "0.4", "--voxel-size", "1.2",
                                            "--min-portal-vessels", "5", "--min-artery-vessels", "3"], True)
    return bld.cases


# --- running and classifying -----------------------------------------------------------------------


def run_case(hepaflow, idx, case, run_root, timeout_s, memory_kb):
    cwd = run_root / f"{idx:04d}"
    cwd.mkdir(parents=True, exist_ok=True)
    script = f"ulimit -v {memory_kb}; exec \"$@\""
    start = time.monotonic()
    # Not --quiet: it silences warnings too, and a may-warn case is judged by its warning.
    proc = subprocess.Popen(["bash", "-c", script, "sweep", hepaflow, *case.argv], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout_s)
        rc = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        rc = None
    seconds = time.monotonic() - start
    err = err.decode(errors="replace")
    shutil.rmtree(cwd, ignore_errors=True)
    return rc, err, seconds


def foreign_lines(command, lines):
    """Lines of stderr that are neither hepaflow's progress and warnings nor its error: ITK, VTK, GDCM."""
    own = re.compile(r"^\s*(hepaflow|task |Run with --help|Could not convert|The following argument|"
                     r"(segment|import|centerlines|graph|solve|perfuse|kl|impedance|check|convert|calibrate|"
                     r"sensitivity|run|phantom|report|plan)\b)")
    return [l for l in lines if not own.match(l)]


def classify(case, rc, err):
    lines = [l for l in err.splitlines() if l.strip()]
    if rc is None:
        return "hang"
    if rc < 0 or rc >= 128:
        return "crash"
    if rc == 3 or "internal error" in err:
        return "internal-error"
    if case.expect == "accept":
        return "ok" if rc == 0 else "control-failed"
    if rc == 2 and "Run with --help" in err:
        return "refused"  # the option parser's documented usage error
    if rc == 1:
        if "out of memory" in err:
            return "out-of-memory"
        error_line = next((l for l in lines if ": error:" in l), lines[-1] if lines else "")
        if case.names is not None and case.names.lower() not in error_line.lower():
            return "refused-unnamed"
        return "refused"
    if rc == 0:
        if case.expect == "refuse":
            return "silent-accept"
        return "accepted-warned" if "warning" in err.lower() else "accepted-quiet"
    return "crash"


OUTCOMES = ["refused", "refused-unnamed", "out-of-memory", "internal-error", "crash", "hang", "silent-accept",
            "accepted-warned", "accepted-quiet", "ok", "control-failed"]
SHORT = {"refused": "refused", "refused-unnamed": "unnamed", "out-of-memory": "OOM", "internal-error": "internal",
         "crash": "crash", "hang": "hang", "silent-accept": "silent", "accepted-warned": "warned",
         "accepted-quiet": "quiet", "ok": "ok", "control-failed": "ctl-fail"}


def table(rows, key, title):
    groups = sorted({r[key] for r in rows})
    cols = [o for o in OUTCOMES if any(r["outcome"] == o for r in rows)]
    width = max(len(g) for g in groups + [title]) + 1
    out = [f"{title:<{width}}" + "".join(f"{SHORT[c]:>9}" for c in cols) + f"{'total':>7}"]
    for g in groups:
        sel = [r for r in rows if r[key] == g]
        out.append(f"{g:<{width}}" + "".join(f"{sum(r['outcome'] == c for r in sel):>9}" for c in cols) + f"{len(sel):>7}")
    out.append(f"{'all':<{width}}" + "".join(f"{sum(r['outcome'] == c for r in rows):>9}" for c in cols) + f"{len(rows):>7}")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hepaflow")
    ap.add_argument("work")
    ap.add_argument("--output", default=None, help="folder of cases.csv (default: WORK)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60)
    ap.add_argument("--memory-kb", type=int, default=4 * 1024 * 1024)
    ap.add_argument("--only", default="", help="comma-separated commands to run")
    args = ap.parse_args()
    hepaflow = str(Path(args.hepaflow).resolve())
    work = Path(args.work).resolve()
    out_dir = Path(args.output).resolve() if args.output else work
    out_dir.mkdir(parents=True, exist_ok=True)
    base = work / "base"
    t0 = time.monotonic()
    verts, faces = make_base(hepaflow, base)
    cases = build_cases(hepaflow, base, work / "cases", verts, faces)
    if args.only:
        keep = set(args.only.split(","))
        cases = [c for c in cases if c.command in keep]
    print(f"bad_input_sweep: {len(cases)} cases (inputs made in {time.monotonic() - t0:.0f} s), "
          f"{args.jobs} at a time, {args.timeout:.0f} s and {args.memory_kb // 1024} MB each", file=sys.stderr)
    rows = [None] * len(cases)
    run_root = work / "runs"
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = {pool.submit(run_case, hepaflow, i, c, run_root, args.timeout, args.memory_kb): i
                   for i, c in enumerate(cases)}
        for n, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            i = futures[fut]
            c = cases[i]
            rc, err, seconds = fut.result()
            outcome = classify(c, rc, err)
            lines = [l for l in err.splitlines() if l.strip()]
            rows[i] = {"id": i, "command": c.command, "input_class": c.input_class, "case": c.what,
                       "expect": c.expect, "outcome": outcome, "exit": "timeout" if rc is None else rc,
                       "seconds": f"{seconds:.2f}", "foreign_lines": len(foreign_lines(c.command, lines)),
                       "message": (next((l for l in lines if ": error:" in l or "internal error" in l), "")
                                   or (lines[-1] if lines else ""))[:300],
                       "argv": " ".join(c.argv)}
            if n % 50 == 0:
                print(f"bad_input_sweep: {n}/{len(cases)} done ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    csv_path = out_dir / "cases.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(table(rows, "input_class", "input class"))
    print()
    print(table(rows, "command", "command"))
    noisy = sum(1 for r in rows if r["outcome"].startswith("refused") and r["foreign_lines"] > 0)
    print(f"\nrefusals with lines not from hepaflow (library chatter): {noisy}; cases: {csv_path}; "
          f"{time.monotonic() - t0:.0f} s in all")
    bad = [r for r in rows if r["outcome"] in ("crash", "internal-error", "hang", "control-failed")]
    for r in bad:
        print(f"  {r['outcome']}: {r['command']}: {r['case']}: {r['message'][:160]}")


if __name__ == "__main__":
    main()
