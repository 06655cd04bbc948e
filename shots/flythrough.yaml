# Fly-through: low and fast between two warehouses, camera straight ahead, then rise and look back.
version: 2
name: warehouse fly-through
vehicle: default
limits: {min_altitude: 2, max_altitude: 50, fence: [[-30, -80], [30, -80], [30, 90], [-30, 90]]}
keyframes:
  - {name: approach, position: [0, -70, 4], heading: 0, pitch: -5, time: 0}
  - {name: gap entry, position: [0, -25, 4], heading: 0, pitch: 0, time: 6}
  - {name: gap exit, position: [0, 25, 4], heading: 0, pitch: 0, time: 11}
  - {name: climb, position: [5, 60, 18], heading: 20, pitch: -10, time: 16}
  - {name: look back, position: [10, 80, 30], heading: 180, pitch: -30, turn: cw, time: 23}
scene:
  - {name: warehouse west, box: {center: [-14, 0, 6], size: [20, 40, 12]}}
  - {name: warehouse east, box: {center: [14, 0, 6], size: [20, 40, 12]}}
  - {ground: {size: 200}}
