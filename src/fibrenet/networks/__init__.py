"""Cross-linked networks: file format, construction, linker kinetics, percolation, connectivity."""
