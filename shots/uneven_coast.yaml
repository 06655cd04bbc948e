# Even times, uneven distances (for optimize-time): 4 s per segment, but legs of 4 to 25 m, as a user
# places keyframes by eye. Fixed-time planning gives fast and slow stretches; time optimisation
# evens them out.
version: 2
name: uneven coast
vehicle: default
keyframes:
  - {name: cliff, position: [0, 0, 20], heading: 90, pitch: -10, time: 0}
  - {name: cove, position: [4, 0, 20], heading: 90, pitch: -12, time: 4}
  - {name: rocks, position: [29, 3, 23], heading: 95, pitch: -15, time: 8}
  - {name: beach, position: [35, 5, 23], heading: 100, pitch: -15, time: 12}
  - {name: headland, position: [59, 12, 26], heading: 110, pitch: -20, time: 16}
  - {name: sea, position: [63, 12, 26], heading: 120, pitch: -10, time: 20}
