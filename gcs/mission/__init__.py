"""Mission items, the files that carry them (.plan, QGC WPL 110), and the trajectory-to-mission encoding."""
