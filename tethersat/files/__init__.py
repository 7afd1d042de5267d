"""What a run writes and reads: results files, provenance, output and scratch folders."""
