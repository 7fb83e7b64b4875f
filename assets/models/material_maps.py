#!/usr/bin/env python3
"""Writes material_maps.gltf next to this file: one 2 m plane (facing +Y, u along +X, v along +Z)
with POSITION, NORMAL, TEXCOORD_0 and TANGENT, and a material with every glTF map as embedded
4x4 PNGs: base colour (sRGB checker), metallic-roughness (G = roughness ramp in x, B = metallic
ramp in y), normal (a tilt ramp, scale 0.8) and emissive (sRGB) x emissiveFactor (1, 0.5, 0.25)
x KHR_materials_emissive_strength 4. Standard library only; rerun to regenerate (deterministic).
tests/material_maps.rs checks what arrives."""
import base64, json, struct, zlib, os

def png(w, h, px):
    raw = b''.join(b'\x00' + bytes(c for x in range(w) for c in px(x, y)) for y in range(h))
    def chunk(t, d):
        return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
            + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))

def uri(data, mime):
    return 'data:%s;base64,%s' % (mime, base64.b64encode(data).decode())

pos = [(-1, 0, -1), (-1, 0, 1), (1, 0, 1), (1, 0, -1)]
nrm = [(0, 1, 0)] * 4
uv = [(0, 0), (0, 1), (1, 1), (1, 0)]
tan = [(1, 0, 0, 1)] * 4
idx = [0, 1, 2, 0, 2, 3]
parts = [b''.join(struct.pack('<3f', *p) for p in pos), b''.join(struct.pack('<3f', *n) for n in nrm),
         b''.join(struct.pack('<2f', *t) for t in uv), b''.join(struct.pack('<4f', *t) for t in tan),
         b''.join(struct.pack('<H', i) for i in idx)]
buf, views = b'', []
for i, p in enumerate(parts):
    views.append({'buffer': 0, 'byteOffset': len(buf), 'byteLength': len(p),
                  'target': 34963 if i == 4 else 34962})
    buf += p + b'\x00' * (-len(p) % 4)
acc = [
    {'bufferView': 0, 'componentType': 5126, 'count': 4, 'type': 'VEC3', 'min': [-1, 0, -1], 'max': [1, 0, 1]},
    {'bufferView': 1, 'componentType': 5126, 'count': 4, 'type': 'VEC3'},
    {'bufferView': 2, 'componentType': 5126, 'count': 4, 'type': 'VEC2'},
    {'bufferView': 3, 'componentType': 5126, 'count': 4, 'type': 'VEC4'},
    {'bufferView': 4, 'componentType': 5123, 'count': 6, 'type': 'SCALAR'},
]
images = [
    png(4, 4, lambda x, y: (230, 200, 160, 255) if (x + y) % 2 == 0 else (120, 140, 200, 255)),
    png(4, 4, lambda x, y: (0, 60 + 60 * x, 40 + 70 * y, 255)),
    png(4, 4, lambda x, y: (100 + 18 * x, 110 + 12 * y, 235, 255)),
    png(4, 4, lambda x, y: (60 * x, 40, 20, 255)),
]
doc = {
    'asset': {'version': '2.0', 'generator': 'assets/models/material_maps.py'},
    'extensionsUsed': ['KHR_materials_emissive_strength'],
    'scene': 0, 'scenes': [{'nodes': [0]}],
    'nodes': [{'name': 'plane', 'mesh': 0}],
    'meshes': [{'name': 'plane', 'primitives': [{'attributes': {'POSITION': 0, 'NORMAL': 1, 'TEXCOORD_0': 2,
                'TANGENT': 3}, 'indices': 4, 'material': 0}]}],
    'materials': [{'name': 'all_maps',
                   'pbrMetallicRoughness': {'baseColorTexture': {'index': 0}, 'metallicFactor': 1.0,
                                            'roughnessFactor': 1.0, 'metallicRoughnessTexture': {'index': 1}},
                   'normalTexture': {'index': 2, 'scale': 0.8},
                   'emissiveTexture': {'index': 3}, 'emissiveFactor': [1.0, 0.5, 0.25],
                   'extensions': {'KHR_materials_emissive_strength': {'emissiveStrength': 4.0}}}],
    'textures': [{'source': i, 'sampler': 0} for i in range(4)],
    'samplers': [{'magFilter': 9729, 'minFilter': 9729}],
    'images': [{'name': n, 'uri': uri(d, 'image/png')} for n, d in zip(['base', 'mr', 'normal', 'emissive'], images)],
    'buffers': [{'byteLength': len(buf), 'uri': uri(buf, 'application/octet-stream')}],
    'bufferViews': views, 'accessors': acc,
}
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'material_maps.gltf')
with open(out, 'w') as f:
    json.dump(doc, f, indent=1)
    f.write('\n')
