std_msgs/Header header
ConnectionStatistics[] stats
