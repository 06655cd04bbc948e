# Even times, uneven distances, and the speed limit in the way: 4 s per segment along a river bend,
# legs of 5 to 42 m (the long ones need the default vehicle's 12 m/s), turns of 5 to 40 deg. Fixed-time
# planning races the long legs and crawls the short ones; optimize-time evens them out.
version: 2
name: uneven river
vehicle: default
keyframes:
  - {name: jetty, position: [0, 0, 15], heading: 80, pitch: -10, time: 0}
  - {name: boathouse, position: [5, 1, 15], heading: 85, pitch: -10, time: 4}
  - {name: bend, position: [45, 12, 18], heading: 110, pitch: -18, time: 8}
  - {name: weir, position: [50, 16, 18], heading: 130, pitch: -20, time: 12}
  - {name: bridge, position: [72, 50, 22], heading: 170, pitch: -25, time: 16}
  - {name: mill, position: [73, 56, 22], heading: 175, pitch: -15, time: 20}
