string topic_name
int16 frequency
string[] variables
