"""Studies on top of runs: mesh-defect measures, PFEM vs A-PFEM comparisons."""
