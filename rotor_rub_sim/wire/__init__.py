"""The topic contract and its messages as bytes: the contract file loader, CDR
encoding/decoding (rosbags typestore and fixed-layout templates, no rclpy) and the
one builder of a sample block's messages, shared by the nodes and direct recording."""
