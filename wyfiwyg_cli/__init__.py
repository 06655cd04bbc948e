"""wyfiwyg: what you fly is what you get.

Aerial video shots described as camera keyframes become smooth, dynamically feasible quadrotor +
gimbal trajectories (the CHI paper's optimiser), previews, mission files and MAVLink flights.
The CLI (``wyfiwyg``) is a thin layer over this package; everything it does can be called from
Python: ``load_shot``, ``plan_shot`` and the modules named in the README.
"""

__version__ = "0.2.0"
