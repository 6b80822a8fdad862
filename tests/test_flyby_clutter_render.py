"""The renderer's nuisances of issue 13: clouds, treeline, glare, other aircraft shapes."""

import numpy as np
import pytest

from flyby.physics.aircraft_mesh import PART_NAMES, aircraft_mesh, business_jet_mesh, turboprop_mesh
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, default_lights, render_photo
from flyby.simulation.scene import CLUTTER, cloud_field

NAMES, LIGHTS = default_lights()


def tower(scale=0.2):
    return CameraModel([0.0, -152.0, 31.0], np.radians([90.0, -2.0, 0.0]), 4400.0, 4400.0,
                       1999.5, 1333.0, [-0.04, 0.01, 0, 0, 0], (4000, 2667), "t").scaled(scale)


@pytest.mark.parametrize("mesh", [business_jet_mesh(), turboprop_mesh()])
def test_other_shapes(mesh):
    v = mesh.vertices_m
    fus = np.unique(mesh.faces[mesh.part == PART_NAMES.index("fuselage")])
    assert v[fus, 0].max() == pytest.approx(mesh.reference_station_m, abs=1e-9)
    assert v[fus, 0].min() == pytest.approx(mesh.reference_station_m
                                            - mesh.fuselage_length_m, abs=1e-9)
    assert np.abs(v[fus, 1]).max() == pytest.approx(mesh.fuselage_diameter_m / 2, rel=1e-6)
    assert v[:, 0].max() <= mesh.reference_station_m + 1e-9
    assert set(np.unique(mesh.part)) == set(range(len(PART_NAMES)))
    fin = np.unique(mesh.faces[mesh.part == PART_NAMES.index("fin")])
    assert v[fin, 2].min() < -0.1 * mesh.fuselage_length_m       # the fin stands up (z down)


def test_high_wing_and_t_tail():
    tp, bj = turboprop_mesh(), business_jet_mesh()
    wing = np.unique(tp.faces[tp.part == PART_NAMES.index("wing")])
    assert tp.vertices_m[wing, 2].mean() < -0.4 * tp.fuselage_diameter_m      # high wing
    st = np.unique(bj.faces[bj.part == PART_NAMES.index("stabilizer")])
    fin = np.unique(bj.faces[bj.part == PART_NAMES.index("fin")])
    assert bj.vertices_m[st, 2].mean() < bj.vertices_m[fin, 2].mean()          # T-tail
    with pytest.raises(ValueError, match="shape must be one of"):
        aircraft_mesh("glider")
    with pytest.raises(ValueError, match="fuselage_diameter_m"):
        turboprop_mesh(10.0, 6.0, 3.0)


def test_clouds_fixed_in_the_world_and_only_in_the_sky():
    nz = Nuisances(clouds=20, cloud_seed=3)
    az = np.radians(np.linspace(20, 160, 400))
    el = np.radians(np.linspace(-5, 30, 200))
    aa, ee = np.meshgrid(az, el)
    d = np.stack([np.cos(ee) * np.cos(aa), np.cos(ee) * np.sin(aa), np.sin(ee)], -1)
    alpha, colour = cloud_field(d, nz)
    assert alpha.max() > 0.3 and np.all(alpha[el < 0] == 0)
    assert np.all((alpha >= 0) & (alpha <= 1))
    again, _ = cloud_field(d, nz)
    assert np.array_equal(alpha, again)
    other, _ = cloud_field(d, Nuisances(clouds=20, cloud_seed=4))
    assert not np.allclose(alpha, other)
    assert np.all(cloud_field(d, Nuisances())[0] == 0)


def test_treeline_hides_the_far_ground_and_the_clutter_is_switchable():
    cam = tower()
    clean = render_photo(cam, LIGHTS, seed=1).image
    again = render_photo(cam, LIGHTS, nuisances=Nuisances(), seed=1).image
    assert np.array_equal(clean, again)
    nz = Nuisances(**CLUTTER, cloud_seed=2)
    img = render_photo(cam, LIGHTS, nuisances=nz, seed=1).image
    # the treeline 620 m beyond the runway: darker than the grass it hides
    v_tree = int(np.round(cam.project([[0.0, 620.0, 0.5 * CLUTTER["treeline_height_m"]]])[0, 1]))
    band = img[v_tree, 20:-20].astype(float).mean(axis=1)
    assert np.median(band) < 0.85 * np.median(clean[v_tree, 20:-20].astype(float).mean(axis=1))
    with pytest.raises(ValueError, match="treeline_y_m"):
        render_photo(cam, LIGHTS, nuisances=Nuisances(treeline_height_m=10, treeline_y_m=5))
    with pytest.raises(ValueError, match="clouds"):
        render_photo(cam, LIGHTS, nuisances=Nuisances(clouds=-1))
