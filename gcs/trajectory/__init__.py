"""From a free polyline to a timed trajectory: quintic B-spline, arc length, trapezoidal timing, sampling, repair."""
