# The type of an object: its key in a database of known objects, and which database.
string key
# Describes the database (a JSON string in ROS' object_recognition stack; empty: none).
string db
