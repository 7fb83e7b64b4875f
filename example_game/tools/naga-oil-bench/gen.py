import re, os, sys
R = os.path.join(os.path.dirname(os.path.abspath(__file__)), '../../../plugin/src/render/') + '/'
def lines(path, a=None, b=None):
    L = open(R + path).read().split('\n')
    return L[(a or 1) - 1:(b or len(L))]
# module -> pieces; conditional imports: (importer, importee) -> cond line
spec = {
 'types': [('shaders/types.inc.wgsl',)],
 'frame': [('shaders/mesh.inc.wgsl', 7, 9)],
 'brdf': [('shaders/lighting.inc.wgsl', 1, 139)],
 'ibl': [('shaders/ibl.inc.wgsl',)],
 'shaping': [('shaping/shaping.inc.wgsl',)],
 'lighting': [('shaders/lighting.inc.wgsl', 140, 180)],
 'mesh': [('shaders/mesh.inc.wgsl', 1, 6), ('shaders/mesh.inc.wgsl', 10, None)],
 'shadow_types': [('shaders/shadow_types.inc.wgsl',)],
 'shadow': [('shaders/shadow.inc.wgsl',)],
 'light_loop': [('shaders/light_loop.inc.wgsl',)],
 'opacity': [('forward/opacity.inc.wgsl',)],
}
order = ['types','frame','brdf','ibl','shaping','lighting','mesh','shadow_types','shadow','light_loop','opacity']
cond = {('lighting','shaping'): 'SHAPING_ANY', ('shaping','ibl'): 'ENVIRONMENT',
        ('light_loop','shadow'): 'SHADOWS', ('light_loop','shaping'): 'SHAPING_ANY',
        ('light_loop','ibl'): 'ENVIRONMENT', ('forward','shadow'): 'SHADOWS'}
def conv(text):
    out = []
    for l in text:
        l = re.sub(r'\b(param|_pad)([0-9])\b', r'\1\2_m', l)
        t = l.strip()
        if t.startswith('#include'):
            continue
        m = re.match(r'(\s*)#if !(\w+)\s*$', l)
        if m: out.append(m.group(1) + '#ifndef ' + m.group(2)); continue
        m = re.match(r'(\s*)#if (\w+)\s*$', l)
        if m: out.append(m.group(1) + '#ifdef ' + m.group(2)); continue
        out.append(l)
    return out
DECL = re.compile(r'^\s*(?:@[^\n]*?\s)?(?:fn|struct|const|alias|override|var(?:<[^>]*>)?)\s+(\w+)')
def decls(body):
    s = set()
    for l in body:
        m = DECL.match(l)
        if m and not l.startswith(' '): s.add(m.group(1))
    return s
def strip_comments(body):
    return [re.sub(r'//.*', '', l) for l in body]
def used(body):
    u = set()
    for l in strip_comments(body):
        if l.strip().startswith('#'): continue
        for m in re.finditer(r'(?<![\.\w])([A-Za-z_]\w*)', l):
            u.add(m.group(1))
    return u
def locals_(body):
    s = set()
    for l in strip_comments(body):
        for m in re.finditer(r'\b(?:let|var)\s+(\w+)', l): s.add(m.group(1))
        if l.lstrip().startswith('fn '):
            for m in re.finditer(r'[(,]\s*(\w+)\s*:', l): s.add(m.group(1))
    return s
bodies = {}
for name in order:
    b = []
    for p in spec[name]:
        b += lines(*p)
    bodies[name] = conv(b)
bodies['mesh'] = '\n'.join(bodies['mesh']).replace('@vertex\nfn vs_main', 'fn mesh_vertex').split('\n')
D = {n: decls(bodies[n]) for n in order}
allnames = {}
for n in order:
    for d in D[n]:
        allnames.setdefault(d, []).append(n)
def imports_for(name, body, avail):
    u = used(body) - D.get(name, set())
    loc = locals_(body)
    imps = {}
    for x in sorted(u):
        owners = [o for o in allnames.get(x, []) if o in avail]
        if not owners: continue
        if x in loc:
            print(f'warn: {name} uses {x} locally and {owners} declares it', file=sys.stderr); continue
        if len(owners) > 1: print(f'warn: {x} in {owners}', file=sys.stderr)
        imps.setdefault(owners[0], []).append(x)
    out = []
    for o in order:
        if o not in imps: continue
        line = f'#import antumbra::{o}::{{{", ".join(imps[o])}}}'
        c = cond.get((name, o))
        out += [f'#ifdef {c}', line, '#endif'] if c else [line]
    return out
os.makedirs(sys.argv[1], exist_ok=True)
for i, name in enumerate(order):
    body = bodies[name]
    imps = imports_for(name, body, order[:i])
    txt = '\n'.join([f'#define_import_path antumbra::{name}', ''] + imps + [''] + body).rstrip() + '\n'
    open(f'{sys.argv[1]}/{name}.wgsl', 'w').write(txt)
# forward top
top = conv(lines('forward/forward.wgsl')) + ['', '@vertex', 'fn vs_main(in: VertexIn) -> VertexOut {', '    return mesh_vertex(in);', '}']
imps = imports_for('forward', top, order)
open(f'{sys.argv[1]}/forward.wgsl', 'w').write('\n'.join(imps + [''] + top) + '\n')
