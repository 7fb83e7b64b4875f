// Depth only: the mesh vertex stage, no fragment stage (tiled forward, clustered).

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
