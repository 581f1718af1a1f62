"""Cross-linked networks: the file format, construction, linker kinetics, percolation, connectivity."""
