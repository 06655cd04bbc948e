# Orbit: a full circle around a lighthouse, the camera kept on it.
# look_at sets heading and pitch at each keyframe only; between keyframes the camera turns by its angles.
version: 2
name: lighthouse orbit
origin: {lat: 50.7245, lon: -1.8650, alt: 12}
vehicle: mavic3
limits: {max_altitude: 60, max_distance: 80}
keyframes:
  - {name: south, position: [0, -40, 25], look_at: [0, 0, 15]}
  - {name: south-east, position: [28.3, -28.3, 26], look_at: [0, 0, 15]}
  - {name: east, position: [40, 0, 27], look_at: [0, 0, 15]}
  - {name: north-east, position: [28.3, 28.3, 28], look_at: [0, 0, 15]}
  - {name: north, position: [0, 40, 29], look_at: [0, 0, 15]}
  - {name: north-west, position: [-28.3, 28.3, 30], look_at: [0, 0, 15]}
  - {name: west, position: [-40, 0, 31], look_at: [0, 0, 15]}
  - {name: south-west, position: [-28.3, -28.3, 32], look_at: [0, 0, 15]}
  - {name: south again, position: [0, -40, 33], look_at: [0, 0, 15]}
scene:
  - {name: lighthouse, cylinder: {center: [0, 0, 11], radius: 3, height: 22}}
  - {name: lamp, point: [0, 0, 20]}
  - {ground: {size: 200}}
