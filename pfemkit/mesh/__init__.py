"""Triangle meshes over the particle cloud: topology (edges, loops, areas), quality, generation, clipping."""
