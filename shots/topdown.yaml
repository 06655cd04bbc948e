# Top-down: camera at nadir sliding over a pier, the image turning slowly (heading is the image top).
version: 2
name: pier top-down
origin: {lat: 43.7696, lon: 11.2558, alt: 50}
vehicle: mavic3
keyframes:
  - {name: start, position: [0, 0, 40], heading: 0, pitch: -90}
  - {name: mid, position: [0, 40, 40], heading: 30, pitch: -90}
  - {name: end, position: [0, 80, 45], heading: 60, pitch: -90}
  - {name: tilt up, position: [0, 95, 50], heading: 60, pitch: -45}
scene:
  - {name: pier, box: {center: [0, 50, 0.5], size: [8, 100, 1]}}
  - {ground: {size: 200}}
