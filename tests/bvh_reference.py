"""An independent, minimal BVH reader and float64 numpy FK used only as a test oracle.

It shares no code with jaxcontact: rotation matrices are composed from the degrees printed in the file
in each joint's channel order, and positions are accumulated joint by joint.
"""

import gzip

import numpy as np


def read_text(path):
    data = open(path, "rb").read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    return data.decode()


def parse(text):
    toks = text.split()
    i = 0
    names, parents, offsets, channels = [], [], [], []
    stack = []
    while toks[i] != "MOTION":
        t = toks[i]
        if t in ("ROOT", "JOINT"):
            names.append(toks[i + 1])
            parents.append(stack[-1] if stack else -1)
            i += 2
        elif t == "End":
            # skip "End Site { OFFSET x y z }"
            i += 8
            continue
        elif t == "{":
            stack.append(len(names) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            offsets.append([float(v) for v in toks[i + 1 : i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(toks[i + 1])
            channels.append(toks[i + 2 : i + 2 + n])
            i += 2 + n
        else:
            i += 1
    n_frames = int(toks[i + 2])
    frame_time = float(toks[i + 5])
    values = np.array(toks[i + 6 :], dtype=np.float64).reshape(n_frames, -1)
    return names, parents, np.array(offsets), channels, values, frame_time


def _axis_matrix(axis, deg):
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == "X":
        m = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == "Y":
        m = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        m = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.moveaxis(np.array(m), (0, 1), (-2, -1))


def fk(text):
    """Global joint positions (F, J, 3) in float64, straight from the file text."""
    names, parents, offsets, channels, values, _ = parse(text)
    F = values.shape[0]
    col = 0
    Rg, Pg = [], []
    for j, chans in enumerate(channels):
        R = np.broadcast_to(np.eye(3), (F, 3, 3))
        t = np.broadcast_to(offsets[j], (F, 3)).copy()
        for k, c in enumerate(chans):
            v = values[:, col + k]
            if c.endswith("rotation"):
                R = R @ _axis_matrix(c[0], v)
            else:
                t[:, "XYZ".index(c[0])] = v
        col += len(chans)
        p = parents[j]
        if p < 0:
            Rg.append(R)
            Pg.append(t)
        else:
            Rg.append(Rg[p] @ R)
            Pg.append(Pg[p] + np.einsum("fij,fj->fi", Rg[p], t))
    return np.stack(Pg, axis=1)
