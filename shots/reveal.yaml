# Reveal: start low behind a wall looking at it, rise over it and tilt to reveal the church behind.
version: 2
name: church reveal
origin: {lat: 41.9022, lon: 12.4539, alt: 30}
vehicle: default
limits: {max_altitude: 80}
keyframes:
  - {name: behind wall, position: [0, -60, 3], heading: 0, pitch: 0}
  - {name: rising, position: [0, -54, 9], heading: 0, pitch: -5}
  - {name: over the wall, position: [0, -40, 20], look_at: [0, 40, 30]}
  - {name: hold on dome, position: [0, -30, 26], look_at: [0, 40, 35], hold: 2}
  - {name: drift right, position: [25, -10, 35], heading: -30, pitch: -20, time: 20}
scene:
  - {name: wall, box: {center: [0, -50, 5], size: [40, 1, 10]}}
  - {name: dome, box: {center: [0, 40, 25], size: [30, 30, 50]}}
  - {ground: {size: 240}}
