# How far a long task is (report 2.6): `done` of `total` units of work, e.g. tile 5/12, object 3/6.
# total = 0: the task counts nothing (text may still say what it is doing).
uint32 done
uint32 total
string unit        # what is counted: "tile", "object", ... ("" when nothing is counted)
string text        # for people: "tile 5/12" ("" when there is nothing to say)
