"""Figures of runs with matplotlib (the ``viz`` extra): fields on the mesh, quick looks, comparisons."""
