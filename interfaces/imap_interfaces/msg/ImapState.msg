# The supervisor's poster: the task it runs, the machine's current state, the operators called.
string task                        # pick_and_place | hand_over | "" (idle)
string state
imap_interfaces/OperatorCall[] calls
