"""gP's filters and measures on cases checkable by hand, and Li's test against the general one."""
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from gp_node.force_closure import hull_force_closure, li_force_closure, primitive_wrenches
from gp_node.l1_batch import l1_qualities
from gp_node.linf_batch import linf_qualities
from gp_node.quality import PENALTY, facet_penalty, l1_quality, linf_quality

MU = 0.5


def box_contacts(x=0.0, half_width=0.02):
    """Gripper-like contacts across a box along X at abscissa x: two on +y, one on -y."""
    pts = np.array([[x + 0.01, half_width, 0], [x - 0.01, half_width, 0], [x, -half_width, 0]])
    nrm = np.array([[0, -1.0, 0], [0, -1.0, 0], [0, 1.0, 0]])
    return pts, nrm


def test_antipodal_box_grasp_is_force_closure_and_one_face_is_not():
    pts, nrm = box_contacts()
    assert li_force_closure(pts[None], nrm[None], MU)[0]
    assert hull_force_closure(pts[None], nrm[None], MU)[0]
    same_face = np.array([[0.01, 0.02, 0], [-0.01, 0.02, 0], [0, 0.02, 0.01]])
    down = np.tile([0, -1.0, 0], (3, 1))
    assert not li_force_closure(same_face[None], down[None], MU)[0]
    assert not hull_force_closure(same_face[None], down[None], MU)[0]


def test_no_friction_no_force_closure_and_collinear_contacts_fail():
    pts, nrm = box_contacts()
    assert not li_force_closure(pts[None], nrm[None], 0.0)[0]
    line = np.array([[0, 0.02, 0], [0, 0, 0.0], [0, -0.02, 0]])
    assert not li_force_closure(line[None], nrm[None], MU)[0]


def test_li_agrees_with_the_general_test_on_random_contacts():
    """Inscribed m-edge pyramids are inside the cone, circumscribed ones contain it: the general
    test with the first implies Li's exact test, which implies the general test with the second."""
    rng = np.random.default_rng(7)
    n, m = 10_000, 6
    pts = rng.normal(size=(n, 3, 3))
    pts /= np.linalg.norm(pts, axis=2, keepdims=True)
    nrm = -pts + 0.3 * rng.normal(size=(n, 3, 3))
    nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
    li = li_force_closure(pts, nrm, MU)
    inner = hull_force_closure(pts, nrm, MU, m)
    outer = hull_force_closure(pts, nrm, MU / np.cos(np.pi / m), m)
    assert 0.1 < li.mean() < 0.6                      # both verdicts are well represented
    assert not (inner & ~li).any()
    assert not (li & ~outer).any()
    assert (li == inner).mean() > 0.95


def random_grasps(rng, n):
    """n random contact triples with inward-ish unit normals, a mass centre and r (the draws in that order)."""
    pts = rng.normal(size=(n, 3, 3))
    nrm = -pts + 0.3 * rng.normal(size=(n, 3, 3))
    nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
    return pts, nrm, rng.normal(size=3) * 0.3, 1.7


def l1(pts, nrm, center, radius, mu=MU):
    return l1_quality(primitive_wrenches(pts[None], nrm[None], center, radius, mu)[0])


@pytest.mark.parametrize("mu, m", [(0.5, 8), (1.0, 8), (0.3, 6)])
def test_batched_l1_agrees_with_qhull_on_random_grasps(mu, m):
    """The exact batched L1 (facets from the three polygons' faces) against scipy's hull."""
    rng = np.random.default_rng(11)
    n = 3000
    pts, nrm, center, radius = random_grasps(rng, n)
    ref = np.array([l1_quality(w) for w in primitive_wrenches(pts, nrm, center, radius, mu, m)])
    q = l1_qualities(pts, nrm, center, radius, mu, m)
    assert (ref > 0).sum() >= 200 and (ref == 0).sum() >= 200   # both kinds well represented
    np.testing.assert_allclose(q, ref, rtol=0, atol=1e-9)


def test_batched_hold_quality_agrees_with_qhull_and_is_lower_off_the_mass_centre():
    """The hold quality (the hull cut by pure forces at the mass centre) against qhull's facets on
    random grasps; on a box, a grasp 6 cm off the mass centre resists less force there than one
    through it (thesis 3.2), while the plain L1 barely sees the offset."""
    from gp_node.quality import hold_quality

    rng = np.random.default_rng(5)
    pts, nrm, center, radius = random_grasps(rng, 600)
    wrenches = primitive_wrenches(pts, nrm, center, radius, MU, 8)
    ref = np.array([hold_quality(w) for w in wrenches])
    q, hold = l1_qualities(pts, nrm, center, radius, MU, 8, hold=True)
    assert (ref > 0).sum() >= 50
    np.testing.assert_allclose(hold, ref, rtol=1e-7, atol=1e-9)
    assert (hold >= q - 1e-12).all()
    centred, off = box_contacts(0.0), box_contacts(0.06)
    (l1c, l1o), (hc, ho) = l1_qualities(np.array([centred[0], off[0]]), np.array([centred[1], off[1]]),
                                        np.zeros(3), 0.15, MU, hold=True)
    assert ho < 0.8 * hc and l1o > 0.8 * l1c, (hc, ho, l1c, l1o)


@pytest.mark.parametrize("mu, m", [(0.5, 4), (1.0, 4), (0.8, 3)])
def test_batched_linf_agrees_with_qhull_on_random_grasps(mu, m):
    """The exact L-infinity (the support function at the Minkowski sum's candidate facet normals)
    against scipy's hull of the (m + 1)^3 sums."""
    rng = np.random.default_rng(3)
    n = 100
    pts, nrm, center, radius = random_grasps(rng, n)
    ref = np.array([linf_quality(w) for w in primitive_wrenches(pts, nrm, center, radius, mu, m)])
    q = linf_qualities(pts, nrm, center, radius, mu, m)
    assert (ref > 0).sum() >= 12 and (ref == 0).sum() >= 12
    np.testing.assert_allclose(q, ref, rtol=0, atol=1e-9)


def test_batched_linf_hold_with_force_bounds_agrees_with_qhull():
    """Each contact's normal force bounded by its own limit (conv({0} U limit_i W_i)): the L-infinity
    quality and its hold quality (the cut by zero torque) against qhull's hull of the Minkowski sums."""
    from gp_node.quality import hold_quality

    def sums(w, lim):
        per = np.concatenate([np.zeros((3, 1, 6)), w.reshape(3, -1, 6) * lim[:, None, None]], 1)
        out = per[0]
        for x in per[1:]:
            out = (out[:, None] + x[None]).reshape(-1, 6)
        return out
    rng = np.random.default_rng(4)
    n = 60
    pts, nrm, center, radius = random_grasps(rng, n)
    lim = rng.uniform(0.5, 2.0, (n, 3))
    w = primitive_wrenches(pts, nrm, center, radius, 1.0, 4)
    q, hold = linf_qualities(pts, nrm, center, radius, 1.0, 4, limits=lim, hold=True)
    assert (q > 0).sum() >= 20
    np.testing.assert_allclose(q, [l1_quality(sums(x, b)) for x, b in zip(w, lim)], rtol=0, atol=1e-9)
    np.testing.assert_allclose(hold, [hold_quality(sums(x, b)) for x, b in zip(w, lim)], rtol=0, atol=1e-9)
    assert (hold >= q - 1e-12).all()


def test_batched_linf_on_symmetric_box_grasps_and_collinear_contacts():
    """Parallel normals and coplanar contacts (degenerate sums) agree with qhull; collinear
    contacts, which resist no torque about their line, give 0; L-infinity >= L1 (a unit sum of
    normal forces is within each force's unit bound)."""
    pts, nrm = zip(*[box_contacts(x) for x in np.linspace(-0.12, 0.12, 13)])
    pts, nrm = np.array(pts), np.array(nrm)
    ref = np.array([linf_quality(w) for w in primitive_wrenches(pts, nrm, np.zeros(3), 0.15, MU, 4)])
    q = linf_qualities(pts, nrm, np.zeros(3), 0.15, MU, 4)
    np.testing.assert_allclose(q, ref, rtol=0, atol=1e-9)
    assert (ref > 0).all() and (q >= l1_qualities(pts, nrm, np.zeros(3), 0.15, MU, 4) - 1e-12).all()
    line = np.array([[[0, 0, 0.03], [0, 0, -0.03], [0, 0, 0.0]]])
    assert linf_qualities(line, np.array([[[0, 0, -1.0], [0, 0, 1], [1, 0, 0]]]), np.zeros(3), 0.1, MU)[0] == 0


def test_batched_l1_on_symmetric_box_grasps():
    """Parallel normals, coplanar contacts: degenerate hulls (merged facets) agree too."""
    pts, nrm = zip(*[box_contacts(x) for x in np.linspace(-0.12, 0.12, 25)])
    pts, nrm = np.array(pts), np.array(nrm)
    ref = [l1(p, n, np.zeros(3), 0.15) for p, n in zip(pts, nrm)]
    np.testing.assert_allclose(l1_qualities(pts, nrm, np.zeros(3), 0.15, MU), ref, rtol=0, atol=1e-9)


def test_quality_is_invariant_to_scaling_and_rotating_the_object():
    pts, nrm = box_contacts(0.004)
    center, radius = np.zeros(3), 0.06
    q = l1(pts, nrm, center, radius)
    assert q > 0
    rot = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    shift = np.array([0.4, -0.2, 0.9])
    for scale in (0.5, 3.0):
        moved = scale * pts @ rot.T + shift
        assert l1(moved, nrm @ rot.T, scale * center @ rot.T + shift, scale * radius) == pytest.approx(q, rel=1e-9)


def test_quality_is_higher_near_the_mass_centre_of_a_long_box():
    radius = np.hypot(0.15, 0.02)   # a 30 cm long box, 4 cm wide, mass centre at the origin
    centre = l1(*box_contacts(0.0), np.zeros(3), radius)
    end = l1(*box_contacts(0.13), np.zeros(3), radius)
    assert centre > end > 0


def test_a_contact_near_a_facet_border_is_penalised():
    box = trimesh.creation.box((0.2, 0.2, 0.2))
    face = 0
    tri = box.vertices[box.faces[face]]
    a, b, c = (np.linalg.norm(tri[1] - tri[2]), np.linalg.norm(tri[2] - tri[0]),
               np.linalg.norm(tri[0] - tri[1]))
    incentre = (a * tri[0] + b * tri[1] + c * tri[2]) / (a + b + c)
    near_corner = 0.9 * tri[0] + 0.05 * tri[1] + 0.05 * tri[2]
    factors = facet_penalty(box, np.array([incentre, near_corner]), np.array([[face], [face]]))
    assert factors[0] == PENALTY[0] and factors[1] == PENALTY[2]
    # facets smaller than the fingertip are not penalised
    assert facet_penalty(box, near_corner[None], np.array([[face]]), min_radius=1.0)[0] == 1.0


def test_robust_quality_is_seeded_and_lower_near_an_edge():
    """The expected L1 under perturbations (robust_quality): a contact 1 mm from a box's edge may
    slide off its face, so the grasp keeps less of its plain L1 than the same grasp moved inwards."""
    from imap_core.raycast import Caster
    from gp_node.robust_quality import robust_l1

    box = trimesh.creation.box((0.04, 0.04, 0.04))
    caster = Caster(box)
    normals = np.array([[[-1.0, 0, 0], [-1, 0, 0], [1, 0, 0]]])
    def grasp(z):
        return np.array([[[0.02, 0.01, z], [0.02, -0.01, z], [-0.02, 0.0, z]]])
    ratios = []
    for z in (0.0, 0.019):
        plain = l1_qualities(grasp(z), normals, np.zeros(3), 0.035, 0.5, 6)[0]
        robust = robust_l1(caster, grasp(z), normals, np.zeros(3), 0.035, 0.5, np.random.default_rng(1), samples=64)
        again = robust_l1(caster, grasp(z), normals, np.zeros(3), 0.035, 0.5, np.random.default_rng(1), samples=64)
        assert robust[0] == again[0] and plain > 0
        ratios.append(robust[0] / plain)
    assert ratios[1] < 0.9 * ratios[0]
