"""Files: the one atomic output writer, ROS bags, progress lines, reading TOML."""
