# One running activity of a module (GenoM activity): its id, the request that started it,
# the codel state it is in, and its status (waiting, running, stopping).
uint32 id
string request
string state
string status
builtin_interfaces/Time started
