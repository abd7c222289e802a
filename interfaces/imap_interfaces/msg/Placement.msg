# A stable placement of an object on a support surface (thesis 2.1.5): the object rests on a face
# of its convex hull whose projection contains the projected mass centre.
string object_id
string support_id
geometry_msgs/Pose pose            # object frame in the world, resting on the support
uint32 face                        # the convex hull face it rests on
float64 margin                     # m: projected mass centre to the support polygon's border
