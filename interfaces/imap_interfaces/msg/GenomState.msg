# Poster /<module>/genom_state: what the module declares and what it is doing now.
builtin_interfaces/Time stamp
string module
ActivityInfo[] activities
TaskInfo[] tasks
string[] control_requests
string[] execution_requests
string[] posters
