"""The gecko domain: the spatula and seta submodels of the paper (sections 2.2-2.3, 5-6), their
pull-off protocols, the Lennard-Jones half-space law, the spatula's fitted tip law, the accuracy
presets and the paper's reported values (``paper``)."""
