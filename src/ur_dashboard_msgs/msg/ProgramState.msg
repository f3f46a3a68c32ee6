# State of the robot program as the dashboard server reports it.
string STOPPED=STOPPED
string PLAYING=PLAYING
string PAUSED=PAUSED

string state
