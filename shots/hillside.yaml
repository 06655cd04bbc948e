# Up the hillside west of ArduPilot SITL's home (CMAC, near Canberra) over the real ground: the
# keyframes are given above the ground, which rises under the shot (SRTM tile S36E149, public
# domain), and the plan keeps limits.ground_clearance above it all the way.
version: 2
name: hillside
origin: {lat: -35.363261, lon: 149.165230, alt: 584}
terrain: terrain/S36E149.hgt.zip
vehicle: default
limits: {ground_clearance: 12, max_above_ground: 100}
keyframes:
  - {name: field, position: [0, 0], above_ground: 15, heading: 270, pitch: -5}
  - {name: first rise, position: [-250, 40], above_ground: 30, heading: 280, pitch: -12, time: 45}
  - {name: over the slope, position: [-600, 90], above_ground: 40, heading: 265, pitch: -20, time: 95}
  - {name: crest view, position: [-950, 60], above_ground: 35, heading: 250, pitch: -8, time: 145}
