"""The objects of chapter 4's tests and benchmarks, as closed meshes (m): letters whose convex parts
can be counted by hand, a mug, a ring, the bottle of Fig. 4.11 and a thin-walled glass."""
from __future__ import annotations

import trimesh

T = trimesh.transformations.translation_matrix


def _box(size, at):
    return trimesh.creation.box(size, transform=T(at))


def _union(meshes):
    return trimesh.boolean.union(meshes, engine="manifold")


def l_shape():
    """In the x-z plane: a 30 x 10 cm foot and a 10 x 20 cm upright on its left end, 10 cm deep."""
    return _union([_box((0.3, 0.1, 0.1), (0.15, 0.05, 0.05)), _box((0.1, 0.1, 0.3), (0.05, 0.05, 0.15))])


def u_shape():
    """The L with a second upright on the right end: 3 convex boxes."""
    return _union([l_shape(), _box((0.1, 0.1, 0.3), (0.25, 0.05, 0.15))])


def t_shape():
    """A 30 x 10 cm bar on a 10 x 20 cm stem, 10 cm deep."""
    return _union([_box((0.3, 0.1, 0.1), (0, 0, 0.25)), _box((0.1, 0.1, 0.2), (0, 0, 0.1))])


def square_ring():
    """A torus-like ring: a 30 cm square frame of 5 x 5 cm bars (genus 1), in the x-z plane."""
    return _union([_box((0.3, 0.05, 0.05), (0, 0, 0.125)), _box((0.3, 0.05, 0.05), (0, 0, -0.125)),
                   _box((0.05, 0.05, 0.3), (0.125, 0, 0)), _box((0.05, 0.05, 0.3), (-0.125, 0, 0))])


def mug_body():
    return trimesh.creation.cylinder(0.04, 0.1, sections=32)


def mug_handle():
    """A bracket on the body's +x side: two arms and a grip, 1.5 cm wide."""
    return _union([_box((0.04, 0.015, 0.012), (0.055, 0, 0.035)), _box((0.04, 0.015, 0.012), (0.055, 0, -0.035)),
                   _box((0.012, 0.015, 0.082), (0.069, 0, 0))])


def mug():
    """An 8 cm wide, 10 cm tall solid mug with a bracket handle (the thesis' mug of Fig. 5.10)."""
    return _union([mug_body(), mug_handle()])


def bottle():
    """A 12 cm wide body (wider than the gripper opens) with a 3 cm neck: thesis Fig. 4.11."""
    return _union([trimesh.creation.cylinder(0.06, 0.22, sections=40, transform=T((0, 0, 0.11))),
                   trimesh.creation.cylinder(0.015, 0.13, sections=24, transform=T((0, 0, 0.275)))])


def glass():
    """A 7 cm wide, 12 cm tall drinking glass: 3 mm walls, a 5 mm bottom, open at the top."""
    return trimesh.boolean.difference([trimesh.creation.cylinder(0.035, 0.12, sections=48),
                                       trimesh.creation.cylinder(0.032, 0.12, sections=48, transform=T((0, 0, 0.005)))],
                                      engine="manifold")


def bar():
    """A 4 x 4 x 30 cm bar along z."""
    return trimesh.creation.box((0.04, 0.04, 0.30))
