#!/usr/bin/env python3
"""Seed corpora for the grainlab libFuzzer targets (bench/fuzz/run.sh): one small valid file per
format, generated here, plus heads of the ImageD11 reference files in ../shared when present."""
import os, struct, sys, zlib

out, shared = sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else ""


def put(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


SCAN = "id,x,y,z,radius\n1,0,0,0.0005,0.0004\n2,0.0009,0,0.0005,0.0004\n3,0,0.0009,0.0005,0.0004\n"
SCANQ = "id,x,y,z,radius,qw,qx,qy,qz,fractured\n1,0,0,0.0005,0.0004,1,0,0,0,0\n2,0.0009,0,0.0005,0.0004,0.7071068,0.7071068,0,0,1\n"
LOAD = "axial_strain,axial_stress,top_force\n0,0,0\n0.01,1000,1.5\n0.02,2500,3.5e0\n"
put("csv", "scan.csv", SCAN)
put("csv", "load.csv", LOAD)
put("csv", "quoted.csv", "# comment\n a , b ,c\r\n1,-2.5e-3,+7\r\n")
put("scan_csv", "scan.csv", SCAN)
put("scan_csv", "scanq.csv", SCANQ)

put("model_toml", "baseline.toml", """format = "grainlab-model/1"
grains = "spheres"
[contact]
law = "linear"
normal_stiffness = 1.0e5
stiffness_ratio = 2.5
friction = [0.2, 0.8]
[damping]
local = 0.7
[time]
density_scaling = 1.0
safety = 0.2
[effects.wall_friction]
enabled = true
mu_wall = 0.2
[effects.gravity]
enabled = false
g = 9.81
""")
put("model_toml", "hertz.toml", 'format = "grainlab-model/1"\n[contact]\nlaw = "hertz"\nshear_modulus = 2.9e10\npoisson = 0.2\n')
put("diagnose_model", "baseline.toml", open(os.path.join(out, "model_toml", "baseline.toml")).read())

MANIFEST = """{"format": "grainlab-experiment/1", "test": "oedometer", "description": "seed",
 "specimen": {"shape": "cylinder", "radius": 0.002, "height": 0.002, "bottom_z": 0.0},
 "grain_material": {"density": 2650.0},
 "loading": {"moving_platen": "top", "axial_strain_rate": 10.0},
 "curves": "load.csv",
 "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}, {"file": "scan_001.csv", "axial_strain": 0.01}]}"""
put("experiment_json", "oedometer.json", MANIFEST)
put("experiment_json", "triaxial_box.json", """{"format": "grainlab-experiment/1", "test": "triaxial",
 "specimen": {"shape": "box", "min": [-0.002, -0.002, 0], "max": [0.002, 0.002, 0.002], "confining_stress": 1e5,
 "lateral_boundary": "rigid_servo"}, "grain_material": {"density": 2650.0},
 "loading": {"moving_platen": "both", "axial_strain_rate": 1.0}, "curves": "load.csv",
 "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}]}""")

# voxel formats: a 4x4x3 volume
vox8 = bytes((i * 7) % 256 for i in range(48))
voxf = struct.pack("<48f", *[float(i % 5) for i in range(48)])
put("nrrd", "u8.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 3\nspacings: 1e-5 1e-5 1e-5\nencoding: raw\n\n" + vox8)
put("nrrd", "f32.nrrd", b"NRRD0005\ntype: float\ndimension: 3\nsizes: 4 4 3\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
    b"space origin: (0,0,0)\nendian: little\nencoding: raw\n\n" + voxf)
put("nrrd", "gzip.nrrd", b"NRRD0004\ntype: ushort\ndimension: 3\nsizes: 4 4 3\nendian: big\nencoding: gzip\n\n" +
    zlib.compress(struct.pack(">48H", *range(48))))
put("metaimage", "u8.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 4 4 3\nElementSpacing = 0.01 0.01 0.01\n"
    "ElementType = MET_UCHAR\nElementDataFile = data.raw\n")
put("metaimage", "local.mha", b"ObjectType = Image\nNDims = 3\nDimSize = 4 4 3\nBinaryDataByteOrderMSB = False\n"
    b"ElementType = MET_FLOAT\nElementDataFile = LOCAL\n" + voxf)
put("metaimage", "zlib.mha", b"ObjectType = Image\nNDims = 3\nDimSize = 4 4 3\nCompressedData = True\n"
    b"ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + zlib.compress(vox8))
put("raw", "u8x4x4x3.bin", bytes([4, 4, 3, 0, 0, 0]) + vox8)
put("raw", "f32x4x4x3.bin", bytes([4, 4, 3, 6, 0, 0x80]) + voxf)


def tiff(pages, w, h, bits, fmt=1):
    """Minimal little-endian multi-page strip TIFF, one strip per page."""
    bps = bits // 8
    data = b""
    ifds = []
    off = 8
    strips = []
    for p in range(pages):
        s = bytes(((p * 31 + i * 3) % 256) for i in range(w * h * bps))
        strips.append((off, len(s)))
        data += s
        off += len(s)
    body = b""
    ifd_offsets = []
    for p in range(pages):
        tags = [(256, 3, 1, w), (257, 3, 1, h), (258, 3, 1, bits), (259, 3, 1, 1), (262, 3, 1, 1),
                (273, 4, 1, strips[p][0]), (277, 3, 1, 1), (278, 3, 1, h), (279, 4, 1, strips[p][1]), (339, 3, 1, fmt)]
        ifd_offsets.append(off + len(body))
        ifd = struct.pack("<H", len(tags))
        for t, typ, cnt, val in tags:
            ifd += struct.pack("<HHI", t, typ, cnt) + (struct.pack("<HH", val, 0) if typ == 3 else struct.pack("<I", val))
        ifd += b"\0\0\0\0"
        body += ifd
    # link the pages
    body = bytearray(body)
    for p in range(pages - 1):
        start = ifd_offsets[p] - off
        n = struct.unpack_from("<H", body, start)[0]
        struct.pack_into("<I", body, start + 2 + 12 * n, ifd_offsets[p + 1])
    return b"II*\0" + struct.pack("<I", ifd_offsets[0]) + data + bytes(body)


put("tiff", "u8x3.tif", tiff(3, 4, 4, 8))
put("tiff", "u16x2.tif", tiff(2, 3, 5, 16))
put("tiff", "f32x2.tif", tiff(2, 2, 2, 32, fmt=3))

# ImageD11 text files: the first byte selects the reader (fuzz_imaged11.cpp)
put("imaged11", "par", b"\x00distance 1593000.0\ny_center 1023.5\nz_center 1023.5\ny_size 200\nz_size 200\n"
    b"tilt_x 0\ntilt_y 0\ntilt_z 0\no11 1\no12 0\no21 0\no22 -1\nwavelength 0.15358\n")
put("imaged11", "flt", b"\x01#  sc  fc  omega  Number_of_pixels  sum_intensity\n100.5 200.25 -12.5 12 3400\n101 199 13 9 2000\n")
put("imaged11", "gve", b"\x024.05 4.05 4.05 90.0 90.0 90.0 F\n# wavelength = 0.2\n# wedge = 0.0\n# ds h k l\n"
    b"0.427 1 1 1\n# xr yr zr xc yc ds eta omega\n0.1 0.2 0.3 1000 1000 0.374 10 20\n")
put("imaged11", "ubi", b"\x034.05 0 0\n0 4.05 0\n0 0 4.05\n\n2.8 2.8 0\n-2.8 2.8 0\n0 0 4.05\n")
put("imaged11", "map", b"\x04#UBI:\n#4.05 0 0\n#0 4.05 0\n#0 0 4.05\n#npks = 12\n")
put("imaged11", "peaks", b"\x05h,k,l,tth,eta,omega\n1,1,1,5.1,30,10\n2,0,0,6.0,-45,80\n")
if shared:
    ref = os.path.join(shared, "reference", "xrd")
    sel = {".par": 0, ".flt": 1, ".gve": 2, ".ubi": 3, ".map": 4}
    n = 0
    for root, _, files in os.walk(ref) if os.path.isdir(ref) else []:
        for f in sorted(files):
            ext = os.path.splitext(f)[1].lower()
            if ext in sel:
                with open(os.path.join(root, f), "rb") as fh:
                    head = b"".join(fh.readlines()[:40])
                put("imaged11", "ref_%d%s" % (n, ext), bytes([sel[ext]]) + head[:4000])
                n += 1

# fusion inputs: the first byte selects the reader (fuzz_fusion_csv.cpp)
put("fusion_csv", "ct", b"\x00id,x,y,z,volume\n1,0,0,0,1e-9\n2,0.001,0,0,2e-9\n")
put("fusion_csv", "xrd", b"\x01id,x,y,z,intensity,completeness,phi1,Phi,phi2\n1,0,0,0,100,0.9,10,20,30\n")
put("fusion_csv", "grains", b"\x02x,y,z,volume,s_xx,s_yy,s_zz,s_xy,s_xz,s_yz\n0,0,0,1e-9,1e6,1e6,1e6,0,0,0\n")
put("fusion_csv", "contacts", b"\x03a,b,boundary,px,py,pz,nx,ny,nz\n1,0,-1,0.001,0,0,1,0,0\n0,-1,2,0,0,-0.0005,0,0,1\n")
put("fusion_csv", "loads", b"\x04boundary,fx,fy,fz,sx,sy,sz\n0,1,0,0,0.1,0.1,0.1\n")
