# One analog I/O pin; domain says whether state is a current (A) or a voltage (V).
uint8 CURRENT=0
uint8 VOLTAGE=1

uint8 pin
uint8 domain
float32 state
