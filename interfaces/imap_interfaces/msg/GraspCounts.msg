# Where the candidates of a grasp search went (cheapest filter first), and the time per stage.
uint32 generated          # grasp frames with contact points
uint32 within_stroke      # the end effector can reach those contacts (opening, finger range)
uint32 force_closure
uint32 collision_free     # the hand alone is free of the object and the obstacles
uint32 reachable          # a collision-free whole-robot configuration exists
float64 seconds_generate
float64 seconds_force_closure
float64 seconds_quality
float64 seconds_collision
float64 seconds_reach
float64 seconds_total
uint32 components         # components of the object planned on (Alg. 15; 0: the whole object only)
