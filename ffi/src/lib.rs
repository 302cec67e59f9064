//! Raw bindings to comedilib.
