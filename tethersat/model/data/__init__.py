"""The atmosphere tables (US76) shipped with tethersat."""
