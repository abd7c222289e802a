# One execution task of a module: its period and its timing (GenoM task statistics).
string name
float64 period             # s; 0 = aperiodic (runs only when an activity is pending)
uint64 cycles
uint64 overruns            # cycles that took longer than the period
float64 last_duration      # s
float64 max_duration       # s
