# Long valley shot: three minutes following a river down a valley, low over the water, climbing
# over a bridge and out over the lake, the camera leading and looking back at the end.
version: 2
name: valley run
origin: {lat: 46.5480, lon: 8.0360, alt: 1050}
vehicle: inspire3
limits: {max_altitude: 120, max_distance: 1500}
timing: {dt: 0.1}
keyframes:
  - {name: source, position: [0, 0, 8], heading: 200, pitch: -10}
  - {name: first bend, position: [-120, -180, 10], heading: 210, pitch: -8}
  - {name: gorge, position: [-160, -380, 14], heading: 180, pitch: -12}
  - {name: meadow, position: [-100, -560, 20], heading: 150, pitch: -15}
  - {name: village, position: [20, -700, 35], heading: 140, pitch: -20}
  - {name: bridge, position: [120, -820, 45], heading: 160, pitch: -10}
  - {name: over bridge, position: [160, -900, 60], heading: 170, pitch: -25}
  - {name: forest, position: [180, -1060, 70], heading: 190, pitch: -20}
  - {name: lake shore, position: [120, -1220, 80], heading: 210, pitch: -15}
  - {name: over the lake, position: [40, -1320, 90], heading: 250, pitch: -10}
  - {name: look back, position: [-20, -1360, 95], heading: 20, pitch: -15, turn: ccw, time: 180}
scene:
  - {name: bridge, box: {center: [130, -840, 20], size: [60, 8, 4]}}
  - {name: church, box: {center: [40, -720, 10], size: [12, 20, 20]}}
  - {ground: {size: 3000}}
