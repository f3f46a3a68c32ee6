# One digital I/O pin or flag.
uint8 pin
bool state
