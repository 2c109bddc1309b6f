"""The mission: quad-fly (fly) builds a mission (mission), starts the graph (launch, processes),
flies it and judges it (flight, monitor, monitor_criteria, progress), and writes its log and
report (flight_log, report)."""
