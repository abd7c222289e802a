# What each filter of the exchange sampler (gp_node.exchange, Alg. 6) removed.
uint32 sampled
uint32 outside_workspaces            # the two workspaces do not meet there
uint32 giver_unreachable             # no IK solution of the giver's arm
uint32 receiver_unreachable
uint32 giver_collides                # with the world, itself, the object (the human's body)
uint32 receiver_collides
uint32 agents_collide                # the giver with the receiver
uint32 unchecked                     # closed chains not checked (enough were valid)
uint32 valid
uint32 from_roadmap                  # valid ones of earlier requests in this scene (Fig. 2.8)
float64 seconds
