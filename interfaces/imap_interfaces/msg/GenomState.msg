# Poster /<module>/genom_state: what the module declares and what it is doing now.
builtin_interfaces/Time stamp
builtin_interfaces/Time started      # when this process of the module started (a respawned module's is later)
string module
ActivityInfo[] activities
TaskInfo[] tasks
string[] control_requests
string[] execution_requests
string[] posters
