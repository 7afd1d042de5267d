"""The FMUs: what each exposes (tables), their models (models/), their build and documentation,
and their C front (front/)."""
