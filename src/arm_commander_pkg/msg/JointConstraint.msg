# Keep a joint within [minimum, maximum] along the whole path (absolute bounds, rad or m).
string joint
float64 minimum
float64 maximum
