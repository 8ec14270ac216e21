"""The coach service over Zenoh (see README)."""
