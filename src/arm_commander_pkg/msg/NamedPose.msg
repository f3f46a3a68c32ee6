# A named joint-space pose of the planning group (e.g. home, stow).
string name
string[] joint_names        # empty in a request = the planning group's order
float64[] positions         # empty in an add request = the current joint positions
