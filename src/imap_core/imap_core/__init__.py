"""imap_core: the ROS-free core every IMAP node shares (plain functions on numpy arrays).

    errors.py      NamedError(name, detail): the `<module>::<name>` exception a request replies with
    mesh_check.py  input meshes checked and repaired (watertight, oriented, with volume)
    inertia.py     mass centre, inertia tensor, principal axes (thesis 3.2.2)
    poses.py       4x4 poses from/to position + quaternion, the angle between two orientations
    friction.py    discretised Coulomb friction cones (thesis eq. 3.14)

Nodes adapt messages to these arrays (genom.convert); no node imports another node.
"""
