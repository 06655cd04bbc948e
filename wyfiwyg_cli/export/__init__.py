"""Mission and trajectory exporters, one module per format (`formats` is the table of them), the
mission played on board by ArduPilot (`ardupilot_script`, `lua/`) and the waypoint mission fitted to
ArduPilot's engine (`ardupilot_mission`)."""
