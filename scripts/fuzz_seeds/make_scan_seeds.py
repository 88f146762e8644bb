#!/usr/bin/env python3
"""Writes the scan fuzz seeds of tests/fuzz_corpus/pcd/ that come from real data (issue 19):
OSD-style PCDs (fields label x y z rgba; binary_compressed organized, binary unorganized, ascii
organized) cut from a window of an Object Segmentation Database scene, and depth PNGs preceded by
their intrinsics file (YAML, and the JSON K-matrix form), the input layout of fuzz_targets.hpp pcd().

usage: scripts/fuzz_seeds/make_scan_seeds.py OSD_SCENE.pcd OUT_DIR
"""
import os, struct, zlib, sys
def lzf_decompress(data, out_len):
    out = bytearray(); i = 0
    while i < len(data):
        ctrl = data[i]; i += 1
        if ctrl < 32:
            n = ctrl + 1; out += data[i:i+n]; i += n
        else:
            n = ctrl >> 5
            if n == 7: n += data[i]; i += 1
            ref = len(out) - ((ctrl & 0x1f) << 8) - 1 - data[i]; i += 1
            for k in range(n + 2): out.append(out[ref + k])
    assert len(out) == out_len, (len(out), out_len)
    return bytes(out)
def lzf_literal(data):
    out = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i:i+32]; out.append(len(chunk) - 1); out += chunk
    return bytes(out)
raw = open(sys.argv[1], 'rb').read()
os.chdir(sys.argv[2])
hdr_end = raw.index(b'DATA binary_compressed\n') + len(b'DATA binary_compressed\n')
csize, usize = struct.unpack('<II', raw[hdr_end:hdr_end+8])
data = lzf_decompress(raw[hdr_end+8:hdr_end+8+csize], usize)
W, H = 640, 480; N = W*H
fields = ['label','x','y','z','rgba']
cols = {f: data[k*4*N:(k+1)*4*N] for k, f in enumerate(fields)}
# The window with the most labels (table, objects, background), then the most finite points.
import math
best = None
for r0 in range(100, 460, 20):
  for c0 in range(100, 620, 20):
    labels=set(); finite=0
    for r in range(r0, r0+12):
      for c in range(c0, c0+16):
        i = r*W+c
        lab = struct.unpack('<I', cols['label'][4*i:4*i+4])[0]
        z = struct.unpack('<f', cols['z'][4*i:4*i+4])[0]
        labels.add(lab); finite += not math.isnan(z)
    score = (len(labels), finite)
    if best is None or score > best[0]: best = (score, r0, c0)
_, r0, c0 = best
w, h = 16, 11
idx = [r*W+c for r in range(r0, r0+h) for c in range(c0, c0+w)]
def header(data_kind, width, height, comment):
    return (f"# .PCD v0.7 - Point Cloud Data file format\n# {comment}\nVERSION 0.7\nFIELDS label x y z rgba\nSIZE 4 4 4 4 4\nTYPE U F F F U\nCOUNT 1 1 1 1 1\n"
            f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {width*height}\nDATA {data_kind}\n").encode()
val = lambda f, i: cols[f][4*i:4*i+4]
# binary_compressed, organized (the OSD layout: fields one after another, LZF literal runs)
soa = b''.join(b''.join(val(f, i) for i in idx) for f in fields)
comp = lzf_literal(soa)
open('osd_label_rgba_compressed.pcd','wb').write(header('binary_compressed', w, h, 'OSD learn0 window %dx%d at row %d col %d (fields label x y z rgba)' % (w,h,r0,c0)) + struct.pack('<II', len(comp), len(soa)) + comp)
# binary, unorganized
aos = b''.join(b''.join(val(f, i) for f in fields) for i in idx)
open('osd_label_rgba_binary.pcd','wb').write(header('binary', w*h, 1, 'OSD learn0 window, unorganized binary'))
# ascii organized, rgba as the packed integer
lines=[]
aw, ah = 8, 6
aidx = [r*W+c for r in range(r0+2, r0+2+ah) for c in range(c0+4, c0+4+aw)]
for i in aidx:
    lab = struct.unpack('<I', val('label', i))[0]; x,y,z = (struct.unpack('<f', val(a, i))[0] for a in 'xyz'); rgba = struct.unpack('<I', val('rgba', i))[0]
    fmt = lambda v: 'nan' if math.isnan(v) else repr(v)
    lines.append(f"{lab} {fmt(x)} {fmt(y)} {fmt(z)} {rgba}")
open('osd_label_rgba_ascii.pcd','wb').write(header('ascii', aw, ah, 'OSD learn0 window, ascii') + ('\n'.join(lines)+'\n').encode())
with open('osd_label_rgba_binary.pcd','ab') as f: f.write(aos)
# depth PNG 32x24 (16-bit mm) of a tilted plane with a box on it, after an intrinsics YAML
def png16(w, h, px):
    raw = b''.join(b'\x00' + b''.join(struct.pack('>H', px(u, v)) for u in range(w)) for v in range(h))
    chunk = lambda t, d: struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 16, 0, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b'')
depth = lambda u, v: 0 if (u + v) % 13 == 0 else (620 - 8*v if 10 <= u < 20 and 8 <= v < 16 else 700 + 4*v)
intr = b"fx: 40.0\nfy: 40.0\ncx: 15.5\ncy: 11.5\nwidth: 32\nheight: 24\n"
open('depth_with_intrinsics_yaml','wb').write(intr + png16(32, 24, depth))
open('depth_with_intrinsics_json','wb').write(b'{"K": [40.0, 0, 15.5, 0, 40.0, 11.5, 0, 0, 1], "image_width": 32, "image_height": 24}\n' + png16(32, 24, depth))
