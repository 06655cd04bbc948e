# Even times, uneven distances over a city block: 13 keyframes at 5 s each, legs from 6 to 35 m.
version: 2
name: uneven city
vehicle: default
limits: {max_altitude: 90}
keyframes:
  - {name: k1, position: [0, 0, 30], heading: 0, pitch: -15, time: 0}
  - {name: k2, position: [0, 6, 31], heading: 5, pitch: -15, time: 5}
  - {name: k3, position: [5, 40, 34], heading: 20, pitch: -20, time: 10}
  - {name: k4, position: [10, 47, 35], heading: 40, pitch: -20, time: 15}
  - {name: k5, position: [42, 55, 38], heading: 80, pitch: -25, time: 20}
  - {name: k6, position: [48, 52, 38], heading: 100, pitch: -25, time: 25}
  - {name: k7, position: [75, 32, 42], heading: 140, pitch: -30, time: 30}
  - {name: k8, position: [78, 26, 42], heading: 160, pitch: -30, time: 35}
  - {name: k9, position: [75, -6, 46], heading: 190, pitch: -30, time: 40}
  - {name: k10, position: [69, -11, 46], heading: 220, pitch: -25, time: 45}
  - {name: k11, position: [38, -22, 42], heading: 250, pitch: -20, time: 50}
  - {name: k12, position: [32, -22, 40], heading: 270, pitch: -20, time: 55}
  - {name: k13, position: [2, -10, 34], heading: 300, pitch: -15, time: 60}
