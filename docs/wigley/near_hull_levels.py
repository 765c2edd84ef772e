#!/usr/bin/env python3
# The fluid particles beside the Wigley hull of cases/wigley_fn025_3d.ron (or its refined
# variant) in one VTU snapshot of a run: by horizontal distance from the hull surface,
# y - b(x, z) in 1 cm bins out to 12 cm, within 0.1 m of the waterline and with x - x_mid
# between U0 and U1 (m; default -1 to 1, the middle body), the count, the share still at
# refinement level 0 and the mean smoothing length. Python's standard library only; reads the
# appended raw arrays that sph-io writes.
#   python3 docs/wigley/near_hull_levels.py <run>/vtk/particles_00006.vtu [U0 U1]
import re, struct, sys
from array import array
f = sys.argv[1]
U0, U1 = (float(sys.argv[2]), float(sys.argv[3])) if len(sys.argv) > 3 else (-1.0, 1.0)
data = open(f, 'rb').read()
head_end = data.index(b'<AppendedData')
head = data[:head_end].decode()
start = data.index(b'_', head_end) + 1
arrays = {}
for m in re.finditer(r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? format="appended" offset="(\d+)"', head):
    t, name, nc, off = m.group(1), m.group(2), int(m.group(3) or 1), int(m.group(4))
    p = start + off
    n = struct.unpack('<Q', data[p:p+8])[0]
    code = {'Float64': 'd', 'UInt8': 'B', 'UInt64': 'Q'}.get(t)
    if code is None:
        continue
    a = array(code); a.frombytes(data[p+8:p+8+n])
    arrays[name] = (a, nc)
P = arrays['Points'][0]
kind, lev, h = arrays['kind'][0], arrays['refinement_level'][0], arrays['smoothing_length'][0]
L, B, T, xm, zw = 2.5, 0.25, 0.15625, 2.5, 0.6
bins = {}
for i in range(len(kind)):
    if kind[i] != 0:
        continue
    x, y, z = P[3*i], P[3*i+1], P[3*i+2]
    u = x - xm
    if not (U0 <= u <= U1) or abs(z - zw) > 0.1:
        continue
    w = min(max(z - zw, -T), 0.0)
    b = 0.5 * B * (1 - (2 * u / L) ** 2) * (1 - (w / T) ** 2)
    k = int((y - b) // 0.01)
    if 0 <= k < 12:
        c = bins.setdefault(k, [0, 0, 0.0])
        c[0] += 1; c[1] += lev[i] == 0; c[2] += h[i]
print("kinds present:", sorted(set(kind)))
for k in range(12):
    if k in bins:
        n, l0, hs = bins[k]
        print(f"{k:3d}-{k+1} cm: n {n:5d}  at level 0 {l0/n:.2f}  mean h {100*hs/n:.2f} cm")
    else:
        print(f"{k:3d}-{k+1} cm: none")
