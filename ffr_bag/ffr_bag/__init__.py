"""Bags of the flexible-spacecraft bench: the recorder, bag reading, replay, and bag -> run results."""
