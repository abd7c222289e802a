# The posters of ObjMod: every object model of the world. /objmod/objects: the whole models
# (shape_msgs/Mesh and flat arrays); /objmod/meshes: the models with their flat mesh arrays,
# written when a model changes (keyed by id and revision); /objmod/poses: the models without
# their meshes, written at every change (moves of a held object included).
std_msgs/Header header
ObjectModel[] objects
