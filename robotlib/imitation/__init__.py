"""The main job: the demonstrator draws, the robot watches, converts and redraws (DESIGN.md §3)."""
