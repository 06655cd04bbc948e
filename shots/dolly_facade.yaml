# Dolly along a facade: the drone slides east at constant height, camera square to the building.
version: 2
name: facade dolly
origin: {lat: 52.3731, lon: 4.8926, alt: 2}
vehicle: inspire3
limits: {max_altitude: 40, fence: [[-60, -40], [60, -40], [60, 5], [-60, 5]]}
keyframes:
  - {name: west end, position: [-45, -15, 12], heading: 0, pitch: -5}
  - {name: left door, position: [-15, -15, 12], heading: 0, pitch: -5}
  - {name: centre, position: [0, -15, 12.5], heading: 0, pitch: -8, hold: 1.5}
  - {name: right door, position: [15, -15, 12], heading: 0, pitch: -5}
  - {name: east end, position: [45, -15, 12], heading: 15, pitch: -5}
scene:
  - {name: facade, box: {center: [0, 8, 10], size: [100, 10, 20]}}
  - {ground: {size: 160}}
