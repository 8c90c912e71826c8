"""The ``size-field`` refiner: Gauss-point insertion against a size field fine at the cutting edge."""

import numpy as np
import pytest

from pfemkit.mesh.topology import boundary_nodes, triangle_areas
from pfemkit.particles import Particles
from pfemkit.plugins import build, spec
from pfemkit.strategies.base import CloudScale, StepMesh
from pfemkit.strategies.delaunay import delaunay
from pfemkit.strategies.size_field import SizeFieldInsertion
from pfemkit.tool import RigidTool

SPACING = 0.05
TOOL = RigidTool.from_geometry(
    rake_angle=10, clearance_angle=7, edge_radius=0.05, depth_of_cut=0.1, edge_x=1.06, top=0.5, height=0.6,
    flank_length=0.3,
)  # fmt: skip


def grid():
    g, h = np.linspace(0.0, 1.0, 21), np.linspace(0.0, 0.5, 11)
    x = np.array([[a, b] for b in h for a in g])
    return Particles.at_rest(x, delaunay(x))


def static_view(particles, tool=TOOL):
    tri = delaunay(particles.x)
    area = triangle_areas(particles.x, tri)
    state = particles.state[tri].mean(axis=1)
    return StepMesh(
        particles.x, particles.x, tri, area, area, state, boundary_nodes(tri), CloudScale.of(particles.x), tool
    )


def test_the_measure_is_the_field_where_it_is_finer_than_the_cloud():
    p = grid()
    view = static_view(p)
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    got = refiner.element_reference(p, view)
    # by hand: the distance of each centroid from the edge's circle, the field, the cloud's own area
    centre, radius = TOOL.edge_arc[0], TOOL.edge_arc[1]
    c = p.x[view.triangles].mean(axis=1)
    d = np.maximum(np.hypot(c[:, 0] - centre[0], c[:, 1] - centre[1]) - radius, 0.0)
    own = SPACING**2 / 2  # every element of the grid is a right triangle with legs of the spacing
    np.testing.assert_allclose(got, np.minimum(own, 0.5 * (0.0125 + 0.5 * d) ** 2), rtol=1e-12)
    assert (got < own * (1 - 1e-9)).sum() > 0 and np.isclose(got, own, rtol=1e-12).sum() > len(got) / 2
    # relative to the cloud: edge_fraction 0.25 of a 0.05 element is the same 0.0125
    relative = SizeFieldInsertion(edge_fraction=0.25, grading=0.5).element_reference(p, view)
    np.testing.assert_allclose(relative, got, rtol=1e-12)
    # no tool, no edge: the paper's measure
    np.testing.assert_allclose(refiner.element_reference(p, static_view(p, tool=None)), own, rtol=1e-12)


def test_repeated_insertion_meets_the_field_and_leaves_the_bulk_alone():
    p = grid()
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    for _ in range(8):
        p = refiner.refine(p, static_view(p))
    view = static_view(p)
    ratio = view.areas_end / refiner.element_reference(p, view)
    assert ratio.max() <= refiner.mu  # every element within mu of the field
    inserted = p.x[21 * 11 :]
    assert len(inserted) > 5
    # only where the field asks for less than the cloud's 0.05: within (0.05 - 0.0125) / 0.5 of the edge,
    # plus the reach of an element's centroid
    centre, radius = TOOL.edge_arc[0], TOOL.edge_arc[1]
    d = np.hypot(*(inserted - centre).T) - radius
    assert d.max() < 0.075 + SPACING


def test_options_are_checked():
    with pytest.raises(ValueError, match="exactly one of edge_size"):
        SizeFieldInsertion()
    with pytest.raises(ValueError, match="exactly one of edge_size"):
        SizeFieldInsertion(edge_size=0.01, edge_fraction=0.5)
    with pytest.raises(ValueError, match="edge_fraction must be in"):
        SizeFieldInsertion(edge_fraction=1.5)
    with pytest.raises(ValueError, match="grading"):
        SizeFieldInsertion(edge_size=0.01, grading=0.0)
    assert isinstance(
        build(spec("refine", {"kind": "size-field", "edge_size": 0.01}, "strategies.refine")), SizeFieldInsertion
    )
