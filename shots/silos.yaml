# Silos: low between two grain silos, swing behind the east one and rise to look down on both. The
# scene is version 2's keep-out: the plan keeps 3 m from each silo, so it bends round the east one
# on the way to "behind east".
version: 2
name: silos fly-through
origin: {lat: 45.4642, lon: 9.19, alt: 120}
vehicle: default
limits: {min_altitude: 2, max_altitude: 60, clearance: 3}
keyframes:
  - {name: approach, position: [0, -50, 10], heading: 0, pitch: -5}
  - {name: gap, position: [0, 0, 10], heading: 0, pitch: 0}
  - {name: behind east, position: [12, 12, 14], heading: 200, pitch: -10, turn: cw}
  - {name: over both, position: [0, 45, 40], look_at: [0, 0, 15], hold: 2}
scene:
  - {name: silo west, cylinder: {center: [-9, 0, 15], radius: 4, height: 30}}
  - {name: silo east, cylinder: {center: [9, 0, 15], radius: 4, height: 30}}
  - {ground: {size: 200}}
