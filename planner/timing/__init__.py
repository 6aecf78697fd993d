"""Time along a plan: rest-to-rest timing of jumps, the time laws that smooth velocity
segments, the trajectory between samples, uniform resampling."""
