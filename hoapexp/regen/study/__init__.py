"""The walk study (``+experiment=walk_opt``) as stages: baseline, exploration, learning iterations, faster
gaits; its settings schema and its metrics."""
