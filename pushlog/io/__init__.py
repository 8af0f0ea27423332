"""I/O edge: the only code that imports mcap and rosbags."""
