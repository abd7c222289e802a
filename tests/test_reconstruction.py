"""ObjMod's models from views (thesis 5.2.3, issue 18), pure: the fusion of simulated wrist-camera
depth views into a TSDF volume (objmod_node.tsdf), the next best view on the semi-sphere
(objmod_node.views), the closed surface (objmod_node.surface) and its accuracy against the true
mesh (objmod_node.accuracy). No ROS.

The scenes: an object standing on a table (a box whose top is the support plane, in every depth
image), the camera on the cells of a semi-sphere of 0.45 m about the object, the sensor's noise
NoiseModel's defaults (2 mm at 0.5 m, grown at slanted incidence, 1 % dropout, 1 mm steps). The
figures are printed (pytest -s): views, integrate ms a view, surface ms, Hausdorff, volume error.
"""
import functools
import time

import numpy as np
import pytest
import trimesh

from camera_node.depth import Intrinsics, render, world_mesh
from camera_node.noise import NoiseModel
from imap_core.mesh_check import checked_mesh, defective_edges
from imap_core.raycast import Caster
from objmod_node import accuracy, mesh_source, surface, tsdf, views

K = Intrinsics.from_fov(320, 240, 60)
TOP = 0.70                 # the table's top (the support plane, the volume's floor)
XY = (0.5, 0.0)            # where the objects stand
RADIUS = 0.45              # the semi-sphere's radius
VOXEL, TRUNCATION, BEHIND = 0.002, 0.006, 0.003
VIEWS = 12                 # views by next_best for the YCB objects (10 leave a 5.5 mm speck on the bleach's cap)


def stand(v, f):
    """The object's vertices stood on the table at XY (its frame's +z up: min z on the top) and the
    ray caster of the scene (object and table)."""
    v = np.asarray(v, float)
    lo, hi = v.min(0), v.max(0)
    obj = v + [XY[0] - (lo[0] + hi[0]) / 2, XY[1] - (lo[1] + hi[1]) / 2, TOP - lo[2]]
    table = trimesh.creation.box(extents=[0.8, 0.8, 0.04])
    pose = np.eye(4)
    pose[:3, 3] = [XY[0], XY[1], TOP - 0.02]
    return obj, Caster(world_mesh([(obj, f, np.eye(4)), (table.vertices, table.faces, pose)]))


def region_of(obj, margin=0.02):
    """A region box about the object on the support (its bottom on the support plane), as the caller
    asks for one."""
    lo, hi = obj.min(0) - margin, obj.max(0) + margin
    lo[2] = TOP
    return lo, hi


def target_of(lo, hi):
    """The semi-sphere's centre: over the region's centre, a third of its height up (as the caller)."""
    return np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, TOP + (hi[2] - TOP) / 3])


def capture(caster, pose, seed, noise=True):
    r = render(caster, pose, K)
    return NoiseModel().apply(r.depth, r.cos_incidence, seed) if noise else r.depth


def reconstruct(v, f, n_views=VIEWS, seed=0, cells=None, **volume_kw):
    """Views chosen by next_best from the cells until n_views (or none left), fused; the figures."""
    obj, caster = stand(v, f)
    lo, hi = region_of(obj)
    kw = dict(truncation=TRUNCATION, behind=BEHIND)
    kw.update(volume_kw)
    vol = tsdf.Volume(lo, hi, kw.pop("voxel", VOXEL), floor=TOP, **kw)
    target = target_of(lo, hi)
    cells = views.cells(target, RADIUS) if cells is None else cells
    taken, fuse_s, coverage = [], [], []
    while len(taken) < n_views:
        i = views.next_best(vol, cells, K, taken, set())
        if i is None:
            break
        pose = views.look_at(cells[i], target)
        depth = capture(caster, pose, seed * 1000 + len(taken) + 1)
        t = time.perf_counter()
        vol.integrate(depth, K, pose)
        fuse_s.append(time.perf_counter() - t)
        taken.append(i)
        coverage.append(vol.coverage())
    t = time.perf_counter()
    sv, sf = surface.closed_surface(vol)
    surface_s = time.perf_counter() - t
    return dict(vol=vol, obj=obj, faces=f, v=sv, f=sf, taken=taken, coverage=coverage,
                integrate_ms=1e3 * float(np.median(fuse_s)), surface_ms=1e3 * surface_s)


def figures(name, r, samples=20000):
    ab, ba = accuracy.hausdorff(r["v"], r["f"], r["obj"], r["faces"], samples=samples, both=True)
    ve = accuracy.volume_error((r["v"], r["f"]), (r["obj"], r["faces"]))
    r.update(hausdorff=max(ab, ba), volume_error=ve)
    print(f"\n{name}: {len(r['taken'])} views {r['taken']}, integrate {r['integrate_ms']:.0f} ms a view, "
          f"surface {r['surface_ms']:.0f} ms ({len(r['f'])} faces), Hausdorff {1e3 * max(ab, ba):.2f} mm "
          f"(model to true {1e3 * ab:.2f}, true to model {1e3 * ba:.2f}), volume error {100 * ve:+.1f} %, "
          f"coverage {r['coverage'][-1]:.3f}")
    return r


def assert_closed(v, f):
    """Watertight and manifold, as every model must be (the same check model.build makes)."""
    mesh, note = checked_mesh(v, f)
    assert note == "", note
    assert mesh.is_watertight and defective_edges(mesh) == 0 and mesh.volume > 0


# the semi-sphere and the camera ---------------------------------------------------------------
def test_cells_lie_on_rings_of_the_semi_sphere():
    c = np.array([0.5, 0.0, 0.8])
    cells = views.cells(c, 0.45)
    assert cells.shape == (8 + 8 + 4 + 1, 3)
    np.testing.assert_allclose(np.linalg.norm(cells - c, axis=1), 0.45)
    elev = np.degrees(np.arcsin((cells[:, 2] - c[2]) / 0.45))
    np.testing.assert_allclose(sorted(set(np.round(elev, 6))), [20, 45, 70, 90])
    np.testing.assert_allclose(views.sphere_centre(cells), c, atol=1e-9)


def test_look_at_points_the_optical_axis_at_the_target_with_the_image_down_towards_the_floor():
    target = np.array([0.5, 0.0, 0.75])
    for p in views.cells(target, 0.45):
        pose = views.look_at(p, target)
        R = pose[:3, :3]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(R[:, 2], (target - p) / np.linalg.norm(target - p), atol=1e-12)
        if abs(R[2, 2]) < 0.99:            # not straight down: x level, y down (REP 103)
            assert abs(R[2, 0]) < 1e-12 and R[2, 1] < 0
    pose = views.look_at([0.5, 0, 1.2], [0.5, 0, 0.75])       # straight down: still a frame
    np.testing.assert_allclose(pose[:3, 2], [0, 0, -1])
    rolled = views.look_at([0.9, 0, 0.9], target, roll=np.pi / 2)
    np.testing.assert_allclose(rolled[:3, 2], views.look_at([0.9, 0, 0.9], target)[:3, 2])
    np.testing.assert_allclose(rolled[:3, 0], views.look_at([0.9, 0, 0.9], target)[:3, 1], atol=1e-12)
    # the target projects onto the principal point of the image the camera takes
    s = trimesh.creation.icosphere(3, 0.01)
    s.apply_translation(target)
    r = render(Caster(s), views.look_at([0.9, 0.2, 1.0], target), K)
    rows, cols = np.nonzero(np.isfinite(r.depth))
    assert abs(rows.mean() - K.cy) < 1 and abs(cols.mean() - K.cx) < 1


# the volume -------------------------------------------------------------------------------------
def test_a_box_on_a_table_from_eight_cells_within_a_few_millimetres_and_five_percent():
    box = trimesh.creation.box(extents=[0.06, 0.08, 0.05])
    r = figures("box 60x80x50 mm", reconstruct(box.vertices, box.faces, n_views=8))
    assert r["hausdorff"] < 0.005
    assert abs(r["volume_error"]) < 0.05
    assert_closed(r["v"], r["f"])
    # the table is gone: nothing of the model lies off the box's footprint nor under its top
    lo, hi = r["obj"].min(0), r["obj"].max(0)
    assert np.all(r["v"][:, :2] > lo[:2] - 0.005) and np.all(r["v"][:, :2] < hi[:2] + 0.005)
    assert r["v"][:, 2].min() >= TOP - 1e-6
    assert r["v"][:, 2].min() < TOP + 0.001          # the unseen bottom closed on the support plane


def test_coverage_grows_with_the_views():
    cyl = trimesh.creation.cylinder(radius=0.035, height=0.1, sections=64)
    r = reconstruct(cyl.vertices, cyl.faces, n_views=6)
    c = r["coverage"]
    print(f"\ncylinder: coverage after each view {np.round(c, 3).tolist()}")
    assert c[0] < c[1] < c[3] < c[5] and c[0] < 0.7 and c[5] > 0.9
    assert_closed(r["v"], r["f"])


def test_nothing_seen_is_a_named_error():
    lo, hi = np.array([0.4, -0.1, TOP]), np.array([0.6, 0.1, TOP + 0.15])
    vol = tsdf.Volume(lo, hi, VOXEL, floor=TOP)
    with pytest.raises(surface.NothingSeen):
        surface.closed_surface(vol)                 # no view at all
    assert vol.coverage() == 0.0
    table = trimesh.creation.box(extents=[0.8, 0.8, 0.04])           # an empty table
    table.apply_translation([XY[0], XY[1], TOP - 0.02])
    caster = Caster(table)
    for i, p in enumerate(views.cells(target_of(lo, hi), RADIUS)[[0, 9, 20]]):
        pose = views.look_at(p, target_of(lo, hi))
        vol.integrate(capture(caster, pose, i), K, pose)
    free, occupied, unknown = vol.states()
    assert free.sum() > 0.5 * free.size and occupied.sum() < 0.001 * free.size
    with pytest.raises(surface.NothingSeen, match="no surface seen|specks"):
        surface.closed_surface(vol)


def test_the_gain_prefers_the_unseen_side_to_a_view_already_taken():
    box = trimesh.creation.box(extents=[0.06, 0.08, 0.05])
    obj, caster = stand(box.vertices, box.faces)
    lo, hi = region_of(obj)
    target = target_of(lo, hi)
    cells = views.cells(target, RADIUS)
    vol = tsdf.Volume(lo, hi, VOXEL, floor=TOP)
    assert views.next_best(vol, cells, K, [], set()) is not None       # something to start from
    a, opposite = 8, 12                              # 45 degrees up, azimuths 22.5 and 202.5 degrees
    np.testing.assert_allclose(cells[opposite, :2] - target[:2], target[:2] - cells[a, :2], atol=1e-12)
    pose = views.look_at(cells[a], target)
    vol.integrate(capture(caster, pose, 1), K, pose)
    g = views.gain(vol, cells, K)
    print(f"\ngain after one view from cell {a}: itself {g[a]:.0f}, the opposite cell {opposite} {g[opposite]:.0f}")
    assert g[opposite] > 3 * g[a]
    best = views.next_best(vol, cells, K, [a], set())
    assert best != a and g[best] > 3 * g[a]
    assert views.next_best(vol, cells, K, [a], {best}) not in (a, best)
    assert views.next_best(vol, cells, K, list(range(len(cells))), set()) is None


# the caller's default region (its cost is bench/reconstruction.py's) -------------------------------
def test_the_default_0_3_m_region_has_2_mm_voxels_and_gives_a_closed_cylinder():
    cyl = trimesh.creation.cylinder(radius=0.035, height=0.1, sections=64)
    obj, caster = stand(cyl.vertices, cyl.faces)
    lo = np.array([XY[0] - 0.15, XY[1] - 0.15, TOP])
    vol = tsdf.Volume(lo, lo + 0.3, floor=TOP)                     # the caller's default region
    assert vol.voxel == pytest.approx(0.002) and vol.shape == (152, 152, 152)
    target = target_of(lo, lo + 0.3)
    cells = views.cells(target, RADIUS)
    ms = []
    for n, i in enumerate([8, 12, 2, 6, 17, 20]):
        pose = views.look_at(cells[i], target)
        depth = capture(caster, pose, n)
        t = time.perf_counter()
        vol.integrate(depth, K, pose)
        ms.append(1e3 * (time.perf_counter() - t))
    t = time.perf_counter()
    v, f = surface.closed_surface(vol)
    surface_ms = 1e3 * (time.perf_counter() - t)
    t = time.perf_counter()
    i = views.next_best(vol, cells, K, [8, 12, 2, 6, 17, 20], set())
    nbv_ms = 1e3 * (time.perf_counter() - t)
    print(f"\n0.3 m region, {np.prod(vol.shape) / 1e6:.1f} M voxels of 2 mm: integrate "
          f"{np.round(ms).astype(int).tolist()} ms a view (median {np.median(ms):.0f}), surface {surface_ms:.0f} ms "
          f"({len(f)} faces), next_best {nbv_ms:.0f} ms")
    assert_closed(v, f)
    assert abs(trimesh.Trimesh(v, f).volume / cyl.volume - 1) < 0.1


# the issue's accuracy targets on YCB objects -------------------------------------------------------
# 021_bleach_cleanser: stands on its flat bottom; its handle is a loop around a through hole (not
# convex, genus 1), the hole seen only from the cells in line with it; 0.25 m tall, it also takes the
# cameras' frusta to the top of the region.
TARGETS = [("005_tomato_soup_can", 0.005, 0.10), ("021_bleach_cleanser", 0.005, 0.10)]


@pytest.mark.parametrize("name,hausdorff,volume", TARGETS)
def test_ycb_objects_from_the_next_best_views_within_the_issues_targets(name, hausdorff, volume):
    v, f = mesh_source.read(f"ycb:{name}")
    r = figures(name, reconstruct(v, f))
    assert_closed(r["v"], r["f"])
    assert r["hausdorff"] <= hausdorff
    assert abs(r["volume_error"]) <= volume


@functools.lru_cache(maxsize=None)
def mug():
    v, f = mesh_source.read("ycb:025_mug")
    return figures("025_mug", reconstruct(v, f))


def test_the_thin_walled_mug_keeps_its_walls_and_handle():
    """025_mug: 1.5 mm walls, a thick base under which the cavity runs on (an undercut no cell of the
    semi-sphere sees into). The walls come out 2-3 mm thick (behind = 3 mm: a sample farther behind
    a surface is not integrated, so the views from inside and outside do not cancel; the weights
    1 / sigma^2 favour the outside's frontal views; the noise's pinholes through them closed); the
    hidden undercut is closed as inside. Over seeds, view orders and regions: Hausdorff 7-9 mm,
    volume +13 to +27 % (the undercut about +10 %, 1 mm more wall over its 200 cm^2 about +14 %),
    off the issue's 5 mm and 10 %: see test_the_mug_within_the_issues_targets."""
    r = mug()
    assert_closed(r["v"], r["f"])
    mesh = trimesh.Trimesh(r["v"], r["f"], process=True)
    assert mesh.euler_number <= 0                    # the handle is a handle (and the noise makes more)
    assert r["hausdorff"] <= 0.012
    assert 0 < r["volume_error"] <= 0.35
    # the cavity is open: a ray down the mug's axis meets its bottom, not its rim
    axis = r["obj"][:, :2].mean(0)
    hit, points, _, _ = Caster(mesh).first([[axis[0], axis[1], TOP + 0.3]], [[0, 0, -1.0]])
    assert hit[0] and points[0, 2] < TOP + 0.01


@pytest.mark.xfail(strict=True, reason="the mug's cavity runs under its thick base ring (an undercut "
                   "hidden from every cell, closed as inside: ~8 mm and ~10 % of its volume), and its "
                   "1.5 mm walls come out 2-3 mm thick; even noise-free from all 21 cells at 1 mm voxels "
                   "the model is 6.3 mm / +13 % off (4.8 mm / +8 % from 75 cells)")
def test_the_mug_within_the_issues_targets():
    r = mug()
    assert r["hausdorff"] <= 0.005 and abs(r["volume_error"]) <= 0.10
