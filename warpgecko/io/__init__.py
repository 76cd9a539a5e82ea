"""Input and output around the engine: command-line types (``cli``), results files written
atomically (``outputs``), figures (``plots``) and Rerun recordings (``recording``)."""
