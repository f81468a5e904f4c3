"""Thin rclpy adapters over core + io (one module per node)."""
