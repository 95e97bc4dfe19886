"""Visualization: the vehicle markers (scene), the visualizer node, the Foxglove live view."""
