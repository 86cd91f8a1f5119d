"""A whole task: its spec, the planned parts and segments, and the plan of segment after segment."""
