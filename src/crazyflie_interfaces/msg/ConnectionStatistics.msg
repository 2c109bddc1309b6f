string uri
uint64 sent_count
uint64 sent_ping_count
uint64 receive_count
uint64 enqueued_count
uint64 ack_count
