"""rosbag2 directories (metadata.yaml + MCAP): writing, reading, info, recovery,
direct recording of a simulation without DDS, and the offline analysis of a bag."""
