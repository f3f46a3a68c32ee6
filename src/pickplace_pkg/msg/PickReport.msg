# The pick-and-place task manager's report: every object's outcome and the totals, published latched
# on every change.
Header header
ObjectOutcome[] objects
uint32 detected
uint32 picked
uint32 placed
uint32 missed
uint32 grasp_attempts
