# One operator (Table 2.1) called by the supervisor: the request, its flag (reply's success), time.
string state                       # the machine's state that called it
string name                        # GP_op, SG_op, CT_op, PP_op, ... or an execution (xarm, fingm)
string request                     # the service, e.g. /gp/plan_grasp_set
bool flag
float64 seconds
string exception
string detail
