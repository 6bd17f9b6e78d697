"""The prose claims (report section ``prose``)."""
