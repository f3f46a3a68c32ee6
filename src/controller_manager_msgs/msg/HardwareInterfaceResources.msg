# The resources (e.g. joints) a controller claims on one hardware interface.
string hardware_interface
string[] resources
