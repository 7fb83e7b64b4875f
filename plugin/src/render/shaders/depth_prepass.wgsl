// Depth only: the mesh vertex stage, no fragment stage (tiled forward, clustered).
