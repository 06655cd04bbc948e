"""The flight over MAVLink: the link, the vehicle's state and parameters, preflight, the mission and
fence protocols, setpoint streaming, the on-board script's files, and the safe hold.

pymavlink is imported only inside these modules (through `link.mavutil()`), so the CLI starts fast.
"""
