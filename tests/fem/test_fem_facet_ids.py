"""A triangle and a quadrilateral with the same element number are two elements, not the
facets of one split element (the readers never give two kinds one number - meshes.validate
refuses it - but a Mesh built by hand can)."""

import numpy as np

import fem
from fem.modal_analysis import modal_analysis
from meshes import Mesh


def test_fem_same_id_in_two_kinds_is_two_elements():
    # a 2 mm strip: one quad (id 1) and one triangle (id 1), clamped at x = 0
    nodes = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float) * 1e-3
    mesh = Mesh(nodes=nodes, cells={"quad4": np.array([[0, 1, 2, 3]]), "tri3": np.array([[1, 4, 2]])},
                regions={"sheet": {"quad4": np.array([0]), "tri3": np.array([0])}},
                node_sets={"clamp": np.array([0, 3])},
                cell_ids={"quad4": np.array([1]), "tri3": np.array([1])})
    steel = fem.Material("steel", 193e9, 0.29, 7930.0)
    model = fem.Model(mesh=mesh, shell_sections={"sheet": fem.ShellSection(5e-5, steel)},
                      supports=[fem.Support(nodes=mesh.node_sets["clamp"])])
    md = modal_analysis(model, n=2).to_modal_data()
    assert md.n_elements == 2 and md.strain_top.shape == (2, 2, 3)
    assert sorted(md.element_area.round(12).tolist()) == [0.5e-6, 1e-6]
