"""What the plan will look like before it flies: the shot sheet's plots (map, altitude, progress,
speed, jerk, angles against their limits), the camera's view of the scene, the contact sheet of
keyframes asked for and delivered, and the preview video. Reads plans; writes pictures."""
