// Depth only: the mesh vertex stage, no fragment stage (tiled forward, clustered).
#import antumbra::mesh::{VertexIn, VertexOut, mesh_vertex}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
