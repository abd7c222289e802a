# One object of the world model (ObjMod): its triangle mesh in the object frame, its pose in the
# world, and its inertial properties (thesis 3.2.2: mass centre, inertia tensor, principal axes).
string id
string source                        # mesh file or library id (e.g. ycb:025_mug)
shape_msgs/Mesh mesh                 # in the object frame, metres
geometry_msgs/Pose pose              # object frame in the world
float64 mass                         # kg (density x volume)
geometry_msgs/Point center_of_mass   # object frame
float64[9] inertia                   # about the mass centre, row-major, object frame
geometry_msgs/Vector3[3] principal_axes   # object frame, by increasing moment
float64[3] principal_moments
bool fixed                           # part of the scene (table, shelf): never grasped
bool support                         # fixed, and its upward faces are support surfaces (tables, shelves)
bool attached                        # held by the robot: it follows the tool frame
geometry_msgs/Pose pose_in_tool      # when attached: the object frame in the tool frame
uint32 revision                      # ObjMod's count of this object's mesh changes (not of its pose)
float64[] vertices                   # the mesh as flat arrays, object frame (x0 y0 z0 x1 ...): /objmod/meshes
uint32[] triangles                   # and /objmod/objects carry them; /objmod/poses carries no mesh
string[] held_by                     # the robot instances whose tool holds it (a two-hand hold: two), the one
                                     # its pose follows first; pose_in_tool is in that one's tool frame
geometry_msgs/Pose[] poses_in_tools  # the object frame in each holder's tool frame (held_by order)
